"""Results against the committed reference (reference_data.py says what and how).

A change of library, compiler or code that moves a gain or the Table 1 flight by more
than 1e-9 fails here; when the move is intended, ``python tests/reference/refresh.py``
rewrites the reference and the commit says why.
"""

import json

import numpy as np
import pytest
from reference_data import END_STATE, GAINS, fly_table1, paper_gains, read_positions

TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def table1(plant_fmus):
    return fly_table1(plant_fmus["LinearHover"].parent)


def test_paper_gains_are_the_committed_ones():
    committed = json.loads(GAINS.read_text(encoding="utf-8"))
    gains = paper_gains()
    assert gains["leader_method"] == committed["leader_method"]
    for key in ("leader_K", "follower_K"):
        np.testing.assert_allclose(gains[key], committed[key], rtol=0, atol=TOLERANCE,
                                   err_msg=key)


def test_table1_end_state_is_the_committed_one(table1):
    end, _ = table1
    committed = json.loads(END_STATE.read_text(encoding="utf-8"))
    assert sorted(end) == sorted(committed)
    names = sorted(committed)
    np.testing.assert_allclose([end[n] for n in names], [committed[n] for n in names],
                               rtol=TOLERANCE, atol=TOLERANCE)


def test_table1_positions_are_the_committed_ones(table1):
    _, positions = table1
    committed = read_positions()
    assert positions.shape == committed.shape == (101, 10)
    np.testing.assert_allclose(positions, committed, rtol=0, atol=TOLERANCE)


def test_the_reference_is_not_the_other_leader_designs():
    # the test above can tell the designs apart: the appendix and Tits-Yang gains fly
    # Table 1 differently by far more than the tolerance (their K_L differ by > 0.1)
    from cosim_formation.control import design_leader, linear_model

    committed = np.array(json.loads(GAINS.read_text(encoding="utf-8"))["leader_K"])
    model = linear_model(mass=2.0)
    for method in ("appendix", "tits-yang"):
        assert np.abs(design_leader(model, method=method).K - committed).max() > 0.1
