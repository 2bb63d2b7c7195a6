import numpy as np
import pytest

from cosim_formation.control.leader import design_leader, leader_control, leader_from_gain
from cosim_formation.control.models import linear_model
from cosim_formation.control.paper import PAPER_LEADER_GAIN, PAPER_LEADER_POLES
from cosim_formation.control.properties import pole_errors
from cosim_formation.errors import ControlDesignError


@pytest.fixture(scope="module")
def model():
    return linear_model(mass=2.0)


def test_designed_gain_places_the_appendix_poles(model):
    leader = design_leader(model)
    eig = np.linalg.eigvals(model.A - model.B @ leader.K)
    # Double poles are sensitive (error ~ sqrt(eps)); 1e-6 is far below the 4 decimals.
    assert pole_errors(eig, PAPER_LEADER_POLES).max() < 1e-6


def test_appendix_gain_rounding_spread_is_small(model):
    # Perturbing the printed gain within its rounding (+-5e-5) moves the poles by < 2e-3.
    rng = np.random.default_rng(3)
    base = np.linalg.eigvals(model.A - model.B @ PAPER_LEADER_GAIN)
    spread = max(
        pole_errors(np.linalg.eigvals(
            model.A - model.B @ (PAPER_LEADER_GAIN + rng.uniform(-5e-5, 5e-5, (4, 12)))),
            base).max()
        for _ in range(200))
    assert spread < 2e-3


def test_appendix_gain_places_half_the_poles_within_rounding(model):
    """The printed gain reproduces 6 of the 12 poles within its rounding spread (2e-3).

    Both copies of -1.9054 +- 1.6368j and one copy of -0.2350 +- 0.0835j are within
    rounding; -3.1214 lands 0.003 away, -0.1737 +- 0.0720j 0.012 away, the other copy of
    -0.2350 +- 0.0835j and -0.5065 about 0.05 away: more than the 4-decimal rounding
    explains, for this model (m = 2 kg, g = 9.81). The closed loop stays Hurwitz with every
    pole within 0.06 of a desired one.
    """
    leader = leader_from_gain(model, PAPER_LEADER_GAIN)
    errors = pole_errors(leader.poles, PAPER_LEADER_POLES)
    assert np.sum(errors < 2e-3) == 6
    assert errors.max() < 0.06
    assert np.all(leader.poles.real < 0.0)


def test_tracks_a_step_without_error(model):
    leader = design_leader(model)
    dc_gain = leader.C @ np.linalg.solve(-leader.A_cl, leader.B_r)
    np.testing.assert_allclose(dc_gain, np.eye(3), atol=1e-9)


def test_control_law_is_the_closed_loop(model):
    leader = design_leader(model)
    rng = np.random.default_rng(0)
    x, r = rng.normal(size=(5, 12)), rng.normal(size=(5, 3))
    u = leader_control(leader, x=x, r=r)
    assert u.shape == (5, 4)
    np.testing.assert_allclose(x @ model.A.T + u @ model.B.T,
                               x @ leader.A_cl.T + r @ leader.B_r.T, atol=1e-10)


def test_wrong_pole_count(model):
    with pytest.raises(ControlDesignError, match=r"expected 12 poles .*found 11"):
        design_leader(model, poles=PAPER_LEADER_POLES[:11])


def test_pole_repeated_more_than_rank_b(model):
    poles = [-1.0] * 5 + [-2.0, -3.0, -4.0, -5.0, -6.0, -7.0, -8.0]
    with pytest.raises(ControlDesignError, match=r"rank\(B\) = 4 times"):
        design_leader(model, poles=poles)


def test_unstable_or_unpaired_poles(model):
    with pytest.raises(ControlDesignError, match="left half plane"):
        design_leader(model, poles=[0.5] + [-1.0 - k for k in range(11)])
    with pytest.raises(ControlDesignError, match="conjugate pairs"):
        design_leader(model, poles=[-1 + 1j] + [-2.0 - k for k in range(11)])


def test_wrong_gain_size(model):
    with pytest.raises(ControlDesignError, match=r"K_L: expected size 4x12, found 3x12"):
        leader_from_gain(model, np.zeros((3, 12)))
