import numpy as np
import pytest

from cosim_formation.control.leader import design_leader, leader_control, leader_from_gain
from cosim_formation.control.models import LinearModel, linear_model
from cosim_formation.control.paper import (
    PAPER_LEADER_AXIS_POLES,
    PAPER_LEADER_GAIN,
    PAPER_LEADER_POLES,
)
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
        design_leader(model, poles=poles, method="tits-yang")


def test_unstable_or_unpaired_poles(model):
    with pytest.raises(ControlDesignError, match="left half plane"):
        design_leader(model, poles=[0.5] + [-1.0 - k for k in range(11)])
    with pytest.raises(ControlDesignError, match="conjugate pairs"):
        design_leader(model, poles=[-1 + 1j] + [-2.0 - k for k in range(11)])


def test_wrong_gain_size(model):
    with pytest.raises(ControlDesignError, match=r"K_L: expected size 4x12, found 3x12"):
        leader_from_gain(model, np.zeros((3, 12)))


def _monic(poles):
    return np.real(np.poly(poles))  # s^k + c1 s^(k-1) + ... + ck


def test_per_axis_gain_is_the_closed_form_of_each_chain(model):
    # Each chain's characteristic polynomial in the gains, from eq. (2) by hand:
    # z: s^2 + (k_vz/m) s + k_z/m; psi: s^2 + k_dpsi s + k_psi;
    # x-theta: s^4 + k_dth s^3 + k_th s^2 - g k_vx s - g k_x (y-phi: + g k_vy s + g k_y).
    g, m = 9.81, 2.0
    K = design_leader(model).K
    p = PAPER_LEADER_AXIS_POLES
    cx, cy, cz, cp = _monic(p[0:4]), _monic(p[4:8]), _monic(p[8:10]), _monic(p[10:12])
    expected = np.zeros((4, 12))
    expected[2, [0, 1, 8, 9]] = [-cx[4] / g, -cx[3] / g, cx[2], cx[1]]
    expected[3, [2, 3, 10, 11]] = [cy[4] / g, cy[3] / g, cy[2], cy[1]]
    expected[0, [4, 5]] = [m * cz[2], m * cz[1]]
    expected[1, [6, 7]] = [cp[2], cp[1]]
    np.testing.assert_allclose(K, expected, rtol=1e-12, atol=1e-14)


def test_per_axis_places_the_appendix_poles_and_is_the_default(model):
    leader = design_leader(model)
    assert leader.method == "per-axis"
    assert pole_errors(leader.poles, PAPER_LEADER_POLES).max() < 1e-12


def test_per_axis_refuses_a_chain_without_its_conjugates(model):
    poles = list(PAPER_LEADER_AXIS_POLES)
    poles[3], poles[8] = poles[8], poles[3]  # the x chain loses one of a pair
    with pytest.raises(ControlDesignError, match=r"states \[0, 1, 8, 9\].*conjugation"):
        design_leader(model, poles=poles)


def test_per_axis_refuses_a_coupled_model(model):
    B = model.B.copy()
    B[5, 2] = 1.0  # u3 also drives vz: the z and x-theta chains share an input
    coupled = LinearModel(A=model.A, B=B, C=model.C)
    with pytest.raises(ControlDesignError, match="tits-yang"):
        design_leader(coupled)


def test_appendix_method_is_the_printed_gain(model):
    leader = design_leader(model, method="appendix")
    np.testing.assert_array_equal(leader.K, PAPER_LEADER_GAIN)
    np.testing.assert_array_equal(leader.desired_poles, PAPER_LEADER_POLES)
    with pytest.raises(ControlDesignError, match="cannot be set"):
        design_leader(model, method="appendix", poles=PAPER_LEADER_POLES)


def test_tits_yang_places_the_appendix_poles(model):
    leader = design_leader(model, method="tits-yang")
    assert pole_errors(leader.poles, PAPER_LEADER_POLES).max() < 1e-6


def test_unknown_method(model):
    with pytest.raises(ControlDesignError, match="per-axis, appendix, tits-yang"):
        design_leader(model, method="ackermann")
