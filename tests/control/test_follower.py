import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from cosim_formation.control.follower import (
    design_follower,
    follower_control,
    riccati_residual,
)
from cosim_formation.control.leader import design_leader, leader_control
from cosim_formation.control.models import LinearModel, linear_model
from cosim_formation.control.paper import PAPER_Q_DIAGONAL, PAPER_R
from cosim_formation.errors import ControlDesignError


@pytest.fixture(scope="module")
def leader():
    return design_leader(linear_model(mass=2.0))


@pytest.fixture(scope="module")
def follower_model():
    return linear_model(mass=0.64)


@pytest.fixture(scope="module")
def design(follower_model, leader):
    return design_follower(follower_model, leader)


def test_augmented_sizes(design):
    aug = design.augmented
    assert aug.A.shape == (27, 27) and aug.B.shape == (27, 4)
    assert aug.B_r.shape == (27, 3) and aug.C.shape == (3, 27)
    assert design.K_I.shape == (4, 3) and design.K_XF.shape == (4, 12)
    assert design.K_XL.shape == (4, 12)
    np.testing.assert_array_equal(np.hstack([design.K_I, design.K_XF, design.K_XL]), design.K)


def test_riccati_solution(design):
    P = design.P
    scale = np.abs(design.augmented.A.T @ P).max() + np.abs(design.Q).max()
    assert riccati_residual(design) < 1e-10 * scale
    np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-9 * np.abs(P).max())
    assert np.linalg.eigvalsh(0.5 * (P + P.T)).min() > 0.0
    np.testing.assert_allclose(design.K, scipy.linalg.solve(PAPER_R, design.augmented.B.T @ P),
                               rtol=1e-9, atol=1e-9)


def test_riccati_matches_scipy(design):
    aug = design.augmented
    P = scipy.linalg.solve_continuous_are(aug.A, aug.B, np.diag(PAPER_Q_DIAGONAL), PAPER_R)
    np.testing.assert_allclose(design.P, P, rtol=1e-6, atol=1e-6 * np.abs(P).max())


def test_closed_loop_is_hurwitz(design):
    assert np.linalg.eigvals(design.A_cl).real.max() < -0.1


def test_control_law_vectorises(design):
    rng = np.random.default_rng(1)
    e_y, x_f, x_l, d = (rng.normal(size=(3, k)) for k in (3, 12, 12, 3))
    u = follower_control(design, e_y=e_y, x_f=x_f, x_l=x_l, separation=d)
    assert u.shape == (3, 4)
    for i in range(3):
        stacked = np.concatenate([e_y[i], x_f[i] - design.E @ d[i], x_l[i]])
        np.testing.assert_allclose(u[i], -design.K @ stacked, rtol=1e-12)


def test_follower_keeps_the_separation(design, leader, follower_model):
    """Closed loop of leader + follower with eq. (21): Y_F - Y_L tends to d."""
    r = np.array([1.0, 0.5, 0.8])
    d = np.array([-0.1, -0.15, -0.05])
    A_l, B_l, A_f, B_f = (leader.model.A, leader.model.B, follower_model.A, follower_model.B)

    def rhs(_t, s):
        x_l, x_f, e_y = s[:12], s[12:24], s[24:]
        u_l = leader_control(leader, x=x_l, r=r)
        u_f = follower_control(design, e_y=e_y, x_f=x_f, x_l=x_l, separation=d)
        de = follower_model.C @ x_f - leader.C @ x_l - d  # de_y/dt = Y_F - Y_L - d
        return np.concatenate([A_l @ x_l + B_l @ u_l, A_f @ x_f + B_f @ u_f, de])

    start = np.zeros(27)
    start[12 + 2] = 0.3  # the follower starts off its slot
    sol = scipy.integrate.solve_ivp(rhs, (0.0, 100.0), start, rtol=1e-9, atol=1e-12)
    end = sol.y[:, -1]
    np.testing.assert_allclose(leader.C @ end[:12], r, atol=1e-4)
    np.testing.assert_allclose(follower_model.C @ end[12:24] - leader.C @ end[:12], d,
                               atol=1e-4)


def test_wrong_q_size(follower_model, leader):
    with pytest.raises(ControlDesignError, match=r"Q: expected 27 diagonal entries .*found 26"):
        design_follower(follower_model, leader, Q=np.ones(26))
    with pytest.raises(ControlDesignError, match=r"Q: expected size 27x27, found 27x26"):
        design_follower(follower_model, leader, Q=np.ones((27, 26)))


def test_r_wrong_size_or_not_definite(follower_model, leader):
    with pytest.raises(ControlDesignError, match=r"R: expected 4 diagonal entries .*found 3"):
        design_follower(follower_model, leader, R=[1.0, 1.0, 1.0])
    with pytest.raises(ControlDesignError, match="R: expected a positive definite"):
        design_follower(follower_model, leader, R=[1.0, 0.0, 1.0, 1.0])
    with pytest.raises(ControlDesignError, match="R: expected a positive definite"):
        design_follower(follower_model, leader, R=[1.0, -2.0, 1.0, 1.0])


def test_q_not_semidefinite(follower_model, leader):
    with pytest.raises(ControlDesignError, match="Q: expected a positive semi-definite"):
        design_follower(follower_model, leader, Q=-np.ones(27))


def test_not_stabilisable(follower_model, leader):
    B = np.array(follower_model.B)
    B[:, 0] = 0.0  # no thrust: z and vz cannot be moved
    broken = LinearModel(A=follower_model.A, B=B, C=follower_model.C)
    with pytest.raises(ControlDesignError, match=r"\(A~, B~\): expected a stabilisable pair"):
        design_follower(broken, leader)
