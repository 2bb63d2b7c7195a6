"""Controllers designed from plant FMUs: the 12-state model of each plant, and its use."""

import numpy as np
import pytest

from cosim_formation.control import (
    design_follower,
    design_leader,
    linear_model,
    linear_model_from_plant,
)
from cosim_formation.control.from_plant import reduce_to_outputs
from cosim_formation.control.models import STATE_NAMES
from cosim_formation.errors import ControlDesignError
from cosim_formation.fmu.linearize import linearize_plant

VELOCITIES = [STATE_NAMES.index(n) for n in ("vx", "vy", "vz")]


@pytest.mark.parametrize("mass", [0.64, 2.0])
def test_nonlinear_plant_gives_equation_2(plant_fmus, mass):
    model = linear_model_from_plant(plant_fmus["Nonlinear"], start={"m": mass})
    ref = linear_model(mass=mass)
    np.testing.assert_allclose(model.A, ref.A, rtol=0, atol=1e-6)
    np.testing.assert_allclose(model.B, ref.B, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(model.C, ref.C)


def test_linear_hover_plant_gives_equation_2_exactly(plant_fmus):
    model = linear_model_from_plant(plant_fmus["LinearHover"], start={"m": 2.0})
    ref = linear_model(mass=2.0)
    np.testing.assert_array_equal(model.A, ref.A)
    np.testing.assert_array_equal(model.B, ref.B)


def test_high_fidelity_without_drag_reduces_to_equation_2(plant_fmus):
    """Residualising the motor lag leaves eq. (2): the allocation inverts the rotor map."""
    model = linear_model_from_plant(plant_fmus["HighFidelity"], start={"c_drag": 0.0})
    ref = linear_model(mass=0.64)
    np.testing.assert_allclose(model.A, ref.A, rtol=0, atol=1e-9)
    np.testing.assert_allclose(model.B, ref.B, rtol=0, atol=1e-9)


def test_high_fidelity_differs_from_equation_2_by_its_drag(plant_fmus):
    c, m = 0.1, 0.64
    model = linear_model_from_plant(plant_fmus["HighFidelity"])
    expected = np.array(linear_model(mass=m).A)
    expected[VELOCITIES, VELOCITIES] = -c / m
    np.testing.assert_allclose(model.A, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(model.B, linear_model(mass=m).B, rtol=0, atol=1e-9)


def full_loops(fmu, *, leader_start, follower_start):
    """Design on the reduced models; close the loops on the full 16-state linearisations.

    Returns the largest real part of the leader's loop (16 states) and of the follower's
    loop on [e_y, x_F] (3 + 16 states; the leader's reference block is Hurwitz by design).
    """
    leader = design_leader(linear_model_from_plant(fmu, start=leader_start))
    follower_model = linear_model_from_plant(fmu, start=follower_start)
    follower = design_follower(follower_model, leader)
    lin_l = linearize_plant(fmu, start=leader_start)
    a_leader = lin_l.A - lin_l.B @ leader.K @ lin_l.C
    lin_f = linearize_plant(fmu, start=follower_start)
    n = lin_f.A.shape[0]
    a_follower = np.block([
        [np.zeros((3, 3)), follower_model.C @ lin_f.C],
        [-lin_f.B @ follower.K_I, lin_f.A - lin_f.B @ follower.K_XF @ lin_f.C],
    ])
    assert a_follower.shape == (3 + n, 3 + n)
    return (np.linalg.eigvals(a_leader).real.max(),
            np.linalg.eigvals(a_follower).real.max())


def test_controllers_designed_from_high_fidelity_stabilise_its_full_model(plant_fmus):
    leader, follower = full_loops(plant_fmus["HighFidelity"], leader_start={"m": 2.0},
                                  follower_start={})
    assert leader < -0.17 and follower < -0.5   # measured -0.1734 and -0.516


def test_a_slow_motor_breaks_the_follower_loop(plant_fmus):
    """The check above can fail: with tau_m = 0.2 s the neglected lag destabilises it."""
    _, follower = full_loops(plant_fmus["HighFidelity"],
                             leader_start={"m": 2.0, "tau_m": 0.2},
                             follower_start={"tau_m": 0.2})
    assert follower > 0.0


def hidden_lag_system(rng, *, eps=0.01):
    """w' = A_w w + H xi, xi' = (G u - xi)/eps, y = M w, states permuted.

    Residualising xi gives y' = M A_w M^-1 y + M H G u.
    """
    A_w, H, G = rng.normal(size=(12, 12)), rng.normal(size=(12, 2)), rng.normal(size=(2, 4))
    M = rng.normal(size=(12, 12)) + 4 * np.eye(12)
    A = np.block([[A_w, H], [np.zeros((2, 12)), -np.eye(2) / eps]])
    B = np.vstack([np.zeros((12, 4)), G / eps])
    C = np.hstack([M, np.zeros((12, 2))])
    order = rng.permutation(14)
    P = np.eye(14)[order]                      # x = P z
    M_inv = np.linalg.inv(M)
    return (P @ A @ P.T, P @ B, C @ P.T, np.zeros((12, 4))), (M @ A_w @ M_inv, M @ H @ G)


def test_reduction_residualises_the_hidden_states():
    (A, B, C, D), (A_expected, B_expected) = hidden_lag_system(np.random.default_rng(7))
    reduced = reduce_to_outputs(A, B, C, D)
    np.testing.assert_allclose(reduced.A, A_expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(reduced.B, B_expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(np.sort(reduced.hidden_poles.real), [-100.0, -100.0])


def test_reduction_of_twelve_states_is_a_change_of_coordinates():
    rng = np.random.default_rng(3)
    A, B, M = rng.normal(size=(12, 12)), rng.normal(size=(12, 4)), rng.normal(size=(12, 12))
    reduced = reduce_to_outputs(A, B, M, np.zeros((12, 4)))
    np.testing.assert_allclose(reduced.A, M @ A @ np.linalg.inv(M), atol=1e-9)
    np.testing.assert_allclose(reduced.B, M @ B, atol=1e-12)


def test_reduction_refuses_what_it_cannot_map():
    (A, B, C, D), _ = hidden_lag_system(np.random.default_rng(1))
    with pytest.raises(ControlDesignError, match="D: expected outputs"):
        reduce_to_outputs(A, B, C, D + 1.0)
    C_bad = C.copy()
    C_bad[0] = C_bad[1]
    with pytest.raises(ControlDesignError, match="rank 11"):
        reduce_to_outputs(A, B, C_bad, D)
    hidden = np.flatnonzero(np.all(C == 0.0, axis=0))
    A_unstable = A.copy()
    A_unstable[hidden, hidden] = 1.0
    with pytest.raises(ControlDesignError, match="must be stable"):
        reduce_to_outputs(A_unstable, B, C, D)
