import control as ct
import numpy as np
import pytest

from cosim_formation.control.analysis import (
    PAPER_TRANSFER,
    analyze,
    closed_loop_transfers,
    leader_transfer,
    pole_errors,
)
from cosim_formation.control.paper import PAPER_HINF_DB, PAPER_HINF_NORM


@pytest.fixture(scope="module")
def result():
    return analyze()


@pytest.fixture(scope="module")
def data(result):
    return result.to_dict()


def sweep(transfer, omega):
    """Independent reference: sigma_max of python-control's frequency response."""
    sys = ct.ss(transfer.A, transfer.B, transfer.C, transfer.D)
    G = np.asarray(ct.frequency_response(sys, omega).complex)
    G = G.reshape(transfer.C.shape[0], transfer.B.shape[1], -1)
    sv = np.linalg.svd(np.moveaxis(G, -1, 0), compute_uv=False)[:, 0]
    return sv.max(), omega[sv.argmax()]


def test_follower_is_controllable(data):
    assert data["follower"]["controllability_rank"] == 12
    # The leader block of the augmented system is not reachable from U.
    assert data["follower"]["augmented_controllability_rank"] == 15


def test_closed_loop_poles_are_stable(data, result):
    poles = np.array([complex(re, im) for re, im in data["closed_loop"]["poles"]])
    assert poles.size == 27
    assert data["closed_loop"]["hurwitz"] and poles.real.max() < 0
    # The leader's placed poles stay poles of the augmented closed loop.
    assert pole_errors(poles, result.leader.desired_poles).size == 12
    assert np.sort(np.abs(np.subtract.outer(result.leader.desired_poles, poles)).min(1)).max() \
        < 1e-6


def test_paper_hinf_is_reproduced(data):
    """Section III.A: peak singular value -18.4 dB, H-infinity norm 0.12 (rounded)."""
    closed = data["closed_loop"]
    assert closed["system"] == PAPER_TRANSFER
    # the paper prints one decimal of the dB value and two of the norm: the bands are half
    # a unit of the last printed digit (ours, -18.4403 dB and 0.11967, lie well inside;
    # round-off of the design and of the norm moves them by ~1e-13)
    assert abs(closed["hinf_norm_db"] - PAPER_HINF_DB) < 0.05
    assert round(closed["hinf_norm"], 2) == PAPER_HINF_NORM


def test_other_transfers_do_not_give_the_paper_number(data):
    for name, norm in data["closed_loop"]["candidates"].items():
        if name != PAPER_TRANSFER:
            assert abs(norm["hinf_norm_db"] - PAPER_HINF_DB) > 0.2, name


@pytest.mark.parametrize("name", ["U -> dY", "r -> dY", "[U, r] -> dY"])
def test_closed_loop_norms_against_a_sweep(result, name):
    transfer = closed_loop_transfers(result.follower)[name]
    norm = result.closed_loop_norms[name]
    omega = np.unique(np.concatenate([
        np.logspace(-4, 3, 4000), norm.peak_frequency * np.linspace(0.99, 1.01, 401)]))
    peak, where = sweep(transfer, omega)
    assert peak <= norm.norm * (1 + 1e-9)
    assert norm.norm == pytest.approx(peak, rel=1e-6)
    assert norm.peak_frequency == pytest.approx(where, rel=1e-3)


def test_leader_norm_against_a_sweep(result, data):
    peak, _ = sweep(leader_transfer(result.leader), np.logspace(-4, 3, 6000))
    assert data["leader"]["G_L_hinf_norm"] == pytest.approx(peak, rel=1e-6)
    assert data["leader"]["G_L_hinf_norm"] >= 1.0  # the DC gain is the identity


def test_gain_infinity_norm(result, data):
    K = result.follower.K
    assert data["follower"]["K_inf_norm"] == pytest.approx(max(np.abs(row).sum() for row in K))


def test_leader_pole_errors_reported(data):
    assert data["leader"]["pole_error_max"] < 1e-6
    assert 0.0 < data["leader"]["appendix_gain"]["pole_error_max"] < 0.06


def test_pole_errors_pairs_optimally():
    desired = np.array([-1.0, -2.0, -3.0 + 1j, -3.0 - 1j])
    actual = np.array([-3.0 - 1.1j, -2.1, -0.9, -3.0 + 1.0j])
    np.testing.assert_allclose(np.sort(pole_errors(actual, desired)), [0.0, 0.1, 0.1, 0.1])
