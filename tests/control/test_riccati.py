"""The Newton refinement of the follower's Riccati solution (control/riccati.py).

Independent checks: exact rational arithmetic (fractions) for the compensated products,
the plain float64 residual of eq. (15) for the refinement, and the structure of the
paper's design (axes that do not couple) for the round-off it removes.
"""

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg

from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.control.follower import augment
from cosim_formation.control.paper import PAPER_Q, PAPER_R
from cosim_formation.control.riccati import (
    EPS,
    accurate_gain,
    dd_matmul,
    kleinman_residual,
    refine_riccati,
)
from cosim_formation.errors import ControlDesignError


@pytest.fixture(scope="module")
def problem():
    leader = design_leader(linear_model(mass=2.0))
    aug = augment(linear_model(mass=0.64), leader)
    A, B, Q, R = np.asarray(aug.A), np.asarray(aug.B), np.asarray(PAPER_Q), np.asarray(PAPER_R)
    return A, B, Q, R, scipy.linalg.solve_continuous_are(A, B, Q, R)


def plain_residual(A, B, Q, R, P):
    """Eq. (15)'s left side in plain float64, largest absolute entry."""
    return np.abs(A.T @ P + P @ A + Q - P @ B @ np.linalg.solve(R, B.T @ P)).max()


def exact_product(x, y):
    return [[sum((Fraction(float(a)) * Fraction(float(b)) for a, b in zip(row, col,
                                                                          strict=True)),
                 Fraction(0)) for col in y.T] for row in x]


def test_compensated_product_is_exact_to_twice_the_precision():
    # products that cancel to 2^-40 of their size: plain float64 keeps a few digits, the
    # pair (high, low) all of them
    rng = np.random.default_rng(3)
    half = rng.normal(size=(3, 4)) * 10.0 ** rng.integers(-6, 7, size=(3, 4))
    x = np.hstack([half, -half * (1 + 2.0**-40)])
    y = np.vstack([rng.normal(size=(4, 5))] * 2)
    high, low = dd_matmul(x, y)
    exact = exact_product(x, y)
    scale = np.abs(x) @ np.abs(y)
    plain = x @ y
    for i in range(3):
        for j in range(5):
            error = abs(Fraction(float(high[i, j])) + Fraction(float(low[i, j])) - exact[i][j])
            assert error <= 64 * EPS**2 * scale[i, j]
            assert abs(high[i, j] - float(exact[i][j])) <= EPS * abs(float(exact[i][j]))
    assert np.abs(plain - high).max() > 1e3 * EPS * np.abs(high).max()  # it did cancel


def test_compensated_product_takes_a_pair():
    rng = np.random.default_rng(4)
    x_high, y = rng.normal(size=(2, 5)), rng.normal(size=(5, 3))
    x_low = x_high * 1e-17
    high, low = dd_matmul((x_high, x_low), y)
    exact = exact_product(x_high, y)
    exact_low = exact_product(x_low, y)
    for i in range(2):
        for j in range(3):
            error = Fraction(float(high[i, j])) + Fraction(float(low[i, j])) \
                - exact[i][j] - exact_low[i][j]
            assert abs(error) <= 64 * EPS**2 * (np.abs(x_high) @ np.abs(y))[i, j]


def test_refinement_lowers_the_residual_to_round_off(problem):
    A, B, Q, R, P0 = problem
    refined = refine_riccati(A, B, Q, R, P0)
    assert refined.steps >= 1
    # independent of the refinement's own arithmetic: the plain float64 residual
    assert plain_residual(A, B, Q, R, refined.P) < plain_residual(A, B, Q, R, P0)
    # round-off of P itself: |A| |P| eps, summed over the 27 terms of a product
    floor = 27 * EPS * (np.abs(A).T @ np.abs(refined.P)).max()
    assert refined.residual_after < refined.residual_before
    assert refined.residual_after <= floor
    np.testing.assert_array_equal(refined.P, refined.P.T)
    np.testing.assert_array_equal(refined.K, accurate_gain(B, R, refined.P))
    # the step corrected the solver's last digits only
    assert np.abs(refined.P - P0).max() <= 1e-9 * np.abs(P0).max()


def test_refined_solution_is_a_fixed_point(problem):
    A, B, Q, R, P0 = problem
    refined = refine_riccati(A, B, Q, R, P0)
    again = refine_riccati(A, B, Q, R, refined.P)
    assert again.steps == 0
    np.testing.assert_array_equal(again.P, refined.P)
    np.testing.assert_array_equal(again.K, refined.K)


def test_refined_gain_does_not_depend_on_the_solvers_last_digits(problem):
    # a BLAS kernel moves the solver's P by about 1e-11 of itself; starting points moved
    # ten times as far end on the same bits
    A, B, Q, R, P0 = problem
    reference = refine_riccati(A, B, Q, R, P0)
    rng = np.random.default_rng(5)
    for _ in range(3):
        noise = rng.normal(size=P0.shape) * 1e-10 * np.abs(P0).max()
        start = P0 + (noise + noise.T) / 2 * (P0 != 0)
        assert np.abs(start - P0).max() > 1e-12 * np.abs(P0).max()
        np.testing.assert_array_equal(refine_riccati(A, B, Q, R, start).K, reference.K)


def test_axes_that_do_not_couple_get_exact_zeros():
    # u1 (thrust) moves z only: its row of K has entries only on e_z, z, vz and the
    # leader's z, vz; the raw solver leaves round-off of ~1e-12 ||K|| there
    design = design_follower(linear_model(mass=0.64), design_leader(linear_model(mass=2.0)))
    z_columns = [2, 3 + 4, 3 + 5, 15 + 4, 15 + 5]
    thrust = np.delete(design.K[0], z_columns)
    np.testing.assert_array_equal(thrust, 0.0)
    assert np.all(design.K[0, z_columns] != 0.0)
    assert np.count_nonzero(design.K) == 25


def test_kleinman_residual_is_eq15_for_the_exact_gain(problem):
    A, B, Q, R, P0 = problem
    K = accurate_gain(B, R, P0)
    plain = A.T @ P0 + P0 @ A + Q - P0 @ B @ np.linalg.solve(R, B.T @ P0)
    # the raw solver's residual is far above round-off, so the two forms must agree on it
    np.testing.assert_allclose(kleinman_residual(A, B, Q, R, P0, K), plain, rtol=0,
                               atol=1e-3 * np.abs(plain).max())


def test_not_finite_is_refused(problem):
    A, B, Q, R, P0 = problem
    P = P0.copy()
    P[0, 0] = np.nan
    with pytest.raises(ControlDesignError, match="expected finite"):
        refine_riccati(A, B, Q, R, P)
