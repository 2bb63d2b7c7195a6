"""Results against the committed reference, within the bands floating point allows.

reference_data.py says what is committed and how each band is derived; bands.json holds
the figures (docs/reproducibility.md quotes them):

- a gain may move by ``GAIN_SAFETY * max(kappa, 1) * eps * ||K||_inf`` (infinity norm
  of the whole matrix), kappa the measured response of the design to round-off of its
  data: about 1e-12 for the follower's K, whose infinity norm is 250;
- the Table 1 positions and end state may move by the most that gains moved by their
  bands change them over 100 s (about 3e-14 m and 4e-14).

A change of library, compiler or code that moves a result by more fails here, and so does
a gain moved by ten times its band (tested below, so that the bands cannot be too wide to
see a change); when the move is intended, ``python tests/reference/refresh.py`` rewrites
the reference and the commit says why.
"""

import json

import numpy as np
import pytest
from reference_data import (
    CONDITION_SAMPLES,
    DIRECTIONS,
    END_STATE,
    EPS,
    GAIN_KEYS,
    GAIN_SAFETY,
    GAINS,
    compare_gain,
    compare_trajectory,
    condition_estimate,
    fly_table1,
    gain_band,
    gain_norm,
    moved_gains,
    paper_gains,
    perturbation,
    read_bands,
    read_positions,
)

#: A change this many times its band must fail the comparison.
CAUGHT = 10.0
#: A change of this fraction of its band must pass it (not 1: a flight at the band on
#: another machine may land a rounding above it).
WITHIN = 0.5


@pytest.fixture(scope="module")
def bands():
    return read_bands()


@pytest.fixture(scope="module")
def committed():
    return json.loads(GAINS.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def table1(plant_fmus):
    return fly_table1(plant_fmus["LinearHover"].parent)


@pytest.fixture(scope="module")
def moved_flights(plant_fmus, committed, bands):
    """Table 1 with the committed gains moved by WITHIN and by CAUGHT times their bands,
    in the direction that moved each trajectory quantity most (flights take 0.1 s)."""
    fmu_dir = plant_fmus["LinearHover"].parent
    flights = {}
    for quantity in ("positions", "end_state"):
        direction = bands[quantity]["direction"]
        for factor in (WITHIN, CAUGHT):
            if (direction, factor) not in flights:
                flights[direction, factor] = fly_table1(
                    fmu_dir, **moved_gains(committed, bands, direction, factor))
    return flights


def end_state_arrays(end):
    committed = json.loads(END_STATE.read_text(encoding="utf-8"))
    assert sorted(end) == sorted(committed)
    names = sorted(committed)
    return np.array([end[n] for n in names]), np.array([committed[n] for n in names])


def test_paper_gains_are_the_committed_ones(committed, bands):
    gains = paper_gains()
    assert gains["leader_method"] == committed["leader_method"]
    for key in GAIN_KEYS:
        compare_gain(key, gains[key], committed[key], bands[key]["band"])


def test_table1_end_state_is_the_committed_one(table1, bands):
    end, _ = table1
    compare_trajectory("end state", *end_state_arrays(end), bands["end_state"]["band"])


def test_table1_positions_are_the_committed_ones(table1, bands):
    _, positions = table1
    committed = read_positions()
    assert positions.shape == committed.shape == (101, 10)
    compare_trajectory("positions", positions, committed, bands["positions"]["band"])


def test_gain_bands_follow_from_the_condition_estimate(committed, bands):
    assert bands["eps"] == EPS and bands["gain_safety"] == GAIN_SAFETY
    assert bands["condition_samples"] == CONDITION_SAMPLES
    # fresh samples of round-off in the data stay within the committed bands
    fresh = condition_estimate(samples=4, seed=7)
    for key in GAIN_KEYS:
        entry = bands[key]
        assert entry["norm"] == gain_norm(committed[key])
        assert entry["band"] == gain_band(committed[key], entry["condition"])
        assert 0.0 < fresh[key] * EPS * entry["norm"] <= entry["band"]


@pytest.mark.parametrize("key", GAIN_KEYS)
@pytest.mark.parametrize("direction", DIRECTIONS)
def test_gain_comparison_catches_ten_times_its_band(committed, bands, key, direction):
    K, band = np.asarray(committed[key]), bands[key]["band"]
    compare_gain(key, K + perturbation(K, direction, WITHIN * band), K, band)
    with pytest.raises(AssertionError, match="above its band"):
        compare_gain(key, K + perturbation(K, direction, CAUGHT * band), K, band)


def test_trajectory_bands_are_what_the_gain_bands_make(bands):
    for quantity in ("positions", "end_state"):
        entry = bands[quantity]
        assert sorted(entry["changes"]) == sorted(DIRECTIONS)
        assert entry["band"] == max(entry["changes"].values()) > 0.0
        assert entry["changes"][entry["direction"]] == entry["band"]


def test_positions_comparison_catches_ten_times_the_gain_bands(moved_flights, bands):
    committed = read_positions()
    band = bands["positions"]["band"]
    direction = bands["positions"]["direction"]
    compare_trajectory("positions", moved_flights[direction, WITHIN][1], committed, band)
    with pytest.raises(AssertionError, match="above its band"):
        compare_trajectory("positions", moved_flights[direction, CAUGHT][1], committed, band)


def test_end_state_comparison_catches_ten_times_the_gain_bands(moved_flights, bands):
    band = bands["end_state"]["band"]
    direction = bands["end_state"]["direction"]
    compare_trajectory("end state", *end_state_arrays(moved_flights[direction, WITHIN][0]),
                       band)
    with pytest.raises(AssertionError, match="above its band"):
        compare_trajectory("end state",
                           *end_state_arrays(moved_flights[direction, CAUGHT][0]), band)


def test_the_reference_is_not_the_other_leader_designs(committed, bands):
    # the gain comparison tells the designs apart: the appendix and Tits-Yang gains lie
    # more than 1e12 bands (over 10 in the infinity norm) from the committed K_L
    from cosim_formation.control import design_leader, linear_model

    K = np.asarray(committed["leader_K"])
    model = linear_model(mass=2.0)
    for method in ("appendix", "tits-yang"):
        other = design_leader(model, method=method).K
        assert gain_norm(other - K) > 1e12 * bands["leader_K"]["band"]
        with pytest.raises(AssertionError, match="above its band"):
            compare_gain("leader_K", other, K, bands["leader_K"]["band"])
