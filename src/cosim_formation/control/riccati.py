"""Newton refinement of a continuous-time Riccati solution, with accurate residuals.

scipy's ``solve_continuous_are`` (which python-control's ``lqr`` calls; it takes the
stable deflating subspace of the extended Hamiltonian pencil by a QZ decomposition) leaves
P and ``K = R^-1 B^T P`` far less accurate than their data define: for the paper's
follower ``||dK||_inf`` is 1.5e4 to 3e4 eps ``||K||_inf``, where round-off of all the data
accounts for 2.3 eps ``||K||_inf``. Those last digits depend on the order in which the
BLAS kernel adds its products, and OpenBLAS picks that kernel for the CPU, so the raw K
differs from one CPU type to another (by 7.5e-10 on entries of 83, see
``docs/reproducibility.md``).

:func:`refine_riccati` removes that part. It takes Kleinman's Newton step for

    A^T P + P A + Q - P B R^-1 B^T P = 0                                   (eq. 15)

from the given P: with ``K = R^-1 B^T P`` and ``A_c = A - B K``, the correction dP solves
the Lyapunov equation ``A_c^T dP + dP A_c = -L(P)``, where

    L(P) = A_c^T P + P A_c + Q + K^T R K

is eq. (15)'s left side up to ``E^T R E``, E the rounding error of K (second order: below
the last bit of L). Newton's step squares the relative error of P, so what decides the
result is how accurately L(P) and K are computed, not how accurately dP is: L(P) and
``B^T P`` are computed in twice the working precision (the compensated products of Ogita,
Rump and Oishi, "Accurate sum and dot product", SIAM J. Sci. Comput. 26, 2005, built
from Dekker's and Knuth's error-free transformations, elementwise numpy arithmetic that
no BLAS kernel takes part in), and the linear solve for K is refined once with such a
residual. dP itself comes from scipy's Bartels-Stewart solver, whose kernel-dependent
error is then a fraction of dP, far below the last bit of P.

The steps stop when a step would move no entry of P by more than the machine epsilon
times the largest entry (converged), or when it would not lower the residual (at most
:data:`MAX_STEPS`). Last, entries of P and K below the machine epsilon times the largest
entry of their matrix are set to zero: such an entry is below what the data define (a
relative change of one epsilon of Q or R moves K by more), so it is round-off of an exact
zero (for the paper's design, the couplings between axes), and it is the one part of the
result a BLAS kernel could still change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim_formation.errors import ControlDesignError

#: Machine epsilon of float64 (2.2e-16).
EPS = float(np.finfo(float).eps)
#: Most Newton steps taken (one is enough from scipy's P).
MAX_STEPS = 4
_SPLIT = 134217729.0  # 2**27 + 1: splits a float64 into two halves of 26 bits

DoubleDouble = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class RefinedRiccati:
    """The result of :func:`refine_riccati`.

    Attributes
    ----------
    P : numpy.ndarray
        The refined stabilising solution, shape (n, n), symmetric.
    K : numpy.ndarray
        ``R^-1 B^T P``, shape (m, n).
    steps : int
        Newton steps taken (0: the given P was kept).
    residual_before, residual_after : float
        Largest absolute entry of eq. (15)'s left side at the given P and at the refined
        one, computed in twice the working precision (same units as Q).

    """

    P: np.ndarray
    K: np.ndarray
    steps: int
    residual_before: float
    residual_after: float


def _two_sum(a: np.ndarray, b: np.ndarray) -> DoubleDouble:
    s = a + b
    v = s - a
    return s, (a - (s - v)) + (b - v)


def _split(a: np.ndarray) -> DoubleDouble:
    c = _SPLIT * a
    high = c - (c - a)
    return high, a - high


def _two_product(a: np.ndarray, b: np.ndarray) -> DoubleDouble:
    p = a * b
    a1, a2 = _split(a)
    b1, b2 = _split(b)
    return p, ((a1 * b1 - p) + a1 * b2 + a2 * b1) + a2 * b2


def _normalise(high: np.ndarray, low: np.ndarray) -> DoubleDouble:
    s = high + low
    return s, low - (s - high)


def dd_matmul(x: np.ndarray | DoubleDouble, y: np.ndarray) -> DoubleDouble:
    """The product ``x @ y`` in twice the working precision.

    Parameters
    ----------
    x : numpy.ndarray or tuple of two numpy.ndarray
        Shape (r, k): float64, or a double-double pair ``(high, low)``.
    y : numpy.ndarray
        Shape (k, c), float64.

    Returns
    -------
    tuple of two numpy.ndarray
        ``(high, low)``, each shape (r, c): the product is ``high + low`` with an error of
        at most about ``k^2 eps^2`` times ``|x| @ |y|`` (algorithm Dot2 of Ogita, Rump and
        Oishi, applied entry by entry). Only elementwise float64 operations are used, so
        the result is the same on every CPU.

    """
    x_high, x_low = (x, None) if isinstance(x, np.ndarray) else x
    high = np.zeros((x_high.shape[0], y.shape[1]))
    low = np.zeros_like(high)
    for k in range(x_high.shape[1]):
        a, b = x_high[:, k : k + 1], y[k : k + 1, :]
        p, p_error = _two_product(a, b)
        high, s_error = _two_sum(high, p)
        low = low + (s_error + p_error)
        if x_low is not None:
            low = low + x_low[:, k : k + 1] * b
    return _normalise(high, low)


def _dd_add(a: DoubleDouble, b: DoubleDouble) -> DoubleDouble:
    s, e = _two_sum(a[0], b[0])
    return _normalise(s, e + (a[1] + b[1]))


def _dd_negate(a: DoubleDouble) -> DoubleDouble:
    return -a[0], -a[1]


def _dd_transpose(a: DoubleDouble) -> DoubleDouble:
    return a[0].T, a[1].T


def accurate_gain(B: np.ndarray, R: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``K = R^-1 B^T P``, to the last bit: ``B^T P`` in twice the working precision.

    Parameters
    ----------
    B : numpy.ndarray
        Input matrix, shape (n, m).
    R : numpy.ndarray
        Input weight, shape (m, m), positive definite.
    P : numpy.ndarray
        Riccati solution, shape (n, n).

    Returns
    -------
    numpy.ndarray
        K, shape (m, n): one LAPACK solve, refined once with the residual
        ``B^T P - R K`` computed in twice the working precision.

    """
    W = dd_matmul(np.ascontiguousarray(B.T), P)
    K = np.linalg.solve(R, W[0])
    r = _dd_add(W, _dd_negate(dd_matmul(R, K)))
    return K + np.linalg.solve(R, r[0] + r[1])


def kleinman_residual(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                      P: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``L(P) = (A - B K)^T P + P (A - B K) + Q + K^T R K``, in twice the working precision.

    With ``K = R^-1 B^T P`` this is eq. (15)'s left side ``A^T P + P A + Q - P B R^-1 B^T
    P`` (their difference, ``E^T R E`` with E the rounding error of K, is second order).

    Parameters
    ----------
    A, B, Q, R : numpy.ndarray
        Shapes (n, n), (n, m), (n, n), (m, m).
    P : numpy.ndarray
        Shape (n, n), symmetric.
    K : numpy.ndarray
        Shape (m, n).

    Returns
    -------
    numpy.ndarray
        Shape (n, n), rounded to float64 once, at the end (same units as Q).

    """
    BtP = dd_matmul(np.ascontiguousarray(B.T), P)
    # U = A^T P - K^T (B^T P); L = U + U^T + Q + K^T (R K), every term in double-double
    U = _dd_add(dd_matmul(np.ascontiguousarray(A.T), P),
                _dd_negate(_dd_transpose(dd_matmul(_dd_transpose(BtP), K))))
    RK = dd_matmul(R, K)
    KtRK = _dd_transpose(dd_matmul(_dd_transpose(RK), K))
    total = _dd_add(_dd_add(U, _dd_transpose(U)), _dd_add((Q, np.zeros_like(Q)), KtRK))
    return total[0] + total[1]


def _flush(M: np.ndarray) -> np.ndarray:
    out = np.array(M, dtype=float)
    out[np.abs(out) <= EPS * np.abs(out).max(initial=0.0)] = 0.0
    return out


def refine_riccati(A: object, B: object, Q: object, R: object, P: object) -> RefinedRiccati:
    """Refine a stabilising solution of eq. (15) by Newton steps (see the module notes).

    Parameters
    ----------
    A : array_like
        State matrix, shape (n, n).
    B : array_like
        Input matrix, shape (n, m).
    Q : array_like
        State weight, shape (n, n), symmetric positive semi-definite.
    R : array_like
        Input weight, shape (m, m), symmetric positive definite.
    P : array_like
        A stabilising solution, shape (n, n), as a Riccati solver gives it (close enough
        for Newton's method: scipy's is within 1e-11 of itself).

    Returns
    -------
    RefinedRiccati

    Raises
    ------
    ControlDesignError
        If a matrix is not finite or a Lyapunov equation of a step has no solution (P
        was not stabilising).

    """
    A_, B_, Q_, R_, P_ = (np.array(m, dtype=float) for m in (A, B, Q, R, P))
    if not all(np.isfinite(m).all() for m in (A_, B_, Q_, R_, P_)):
        raise ControlDesignError("Riccati refinement: expected finite A, B, Q, R and P")
    return _refine(A_, B_, Q_, R_, 0.5 * (P_ + P_.T))


def _refine(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, P: np.ndarray
            ) -> RefinedRiccati:
    import scipy.linalg

    K = accurate_gain(B, R, P)
    residual = kleinman_residual(A, B, Q, R, P, K)
    before = now = float(np.abs(residual).max())
    steps = 0
    for _ in range(MAX_STEPS):
        try:
            dP = scipy.linalg.solve_continuous_lyapunov((A - B @ K).T, -residual)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise ControlDesignError(f"Riccati refinement: the Lyapunov equation of a "
                                     f"Newton step has no solution ({exc})") from exc
        if not np.isfinite(dP).all() or np.abs(dP).max() <= EPS * np.abs(P).max():
            break  # converged: the step moves no entry by more than round-off
        P_next = P + dP
        P_next = 0.5 * (P_next + P_next.T)
        K_next = accurate_gain(B, R, P_next)
        residual_next = kleinman_residual(A, B, Q, R, P_next, K_next)
        if float(np.abs(residual_next).max()) >= now:
            break  # no progress
        P, K, residual = P_next, K_next, residual_next
        now = float(np.abs(residual).max())
        steps += 1
    P = _flush(P)
    K = _flush(accurate_gain(B, R, P))
    after = float(np.abs(kleinman_residual(A, B, Q, R, P, K)).max())
    return RefinedRiccati(P=P, K=K, steps=steps, residual_before=before,
                          residual_after=after)
