"""Structural properties of a state-space pair: controllability, stabilisability, poles."""

from __future__ import annotations

import numpy as np


def controllability_rank(A: np.ndarray, B: np.ndarray) -> int:
    """Rank of the controllability matrix ``P = [B, A B, ..., A^(n-1) B]`` (the paper's P).

    Equal to n for a controllable pair.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, shape (n, n).
    B : numpy.ndarray
        Input matrix, shape (n, m).

    Returns
    -------
    int
        Numerical rank (SVD with numpy's default tolerance).

    """
    import control as ct  # python-control only when designing

    return int(np.linalg.matrix_rank(np.asarray(ct.ctrb(A, B))))


def uncontrollable_unstable_modes(
    A: np.ndarray, B: np.ndarray, *, tol: float = 1e-9
) -> np.ndarray:
    """Eigenvalues with Re >= 0 that the input cannot move (PBH test).

    A mode ``lam`` is uncontrollable when ``[A - lam I, B]`` loses rank. The pair is
    stabilisable exactly when this list is empty.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, shape (n, n).
    B : numpy.ndarray
        Input matrix, shape (n, m).
    tol : float, optional
        Relative tolerance on the smallest singular value of ``[A - lam I, B]``.

    Returns
    -------
    numpy.ndarray
        Complex eigenvalues, shape (k,), k >= 0.

    """
    n = A.shape[0]
    scale = max(float(np.linalg.norm(np.hstack([A, B]), 2)), 1.0)
    bad = []
    for lam in np.unique(np.round(np.linalg.eigvals(A), 9)):
        if lam.real < -tol * scale:
            continue
        pencil = np.hstack([A - lam * np.eye(n), B])
        if np.linalg.svd(pencil, compute_uv=False)[-1] <= tol * scale:
            bad.append(lam)
    return np.array(bad, dtype=complex)


def is_hurwitz(A: np.ndarray) -> bool:
    """Whether every eigenvalue of A has a strictly negative real part.

    Parameters
    ----------
    A : numpy.ndarray
        Square matrix, shape (n, n).

    Returns
    -------
    bool

    """
    return bool(np.all(np.linalg.eigvals(A).real < 0.0))


def pole_errors(actual: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """Distance of each desired pole to its partner in an optimal one-to-one pairing.

    Parameters
    ----------
    actual, desired : numpy.ndarray
        Complex poles, shape (n,) each.

    Returns
    -------
    numpy.ndarray
        ``|actual_j - desired_i|`` for the pairing that minimises the total distance,
        in the order of ``desired``, shape (n,).

    """
    cost = np.abs(np.subtract.outer(np.asarray(desired), np.asarray(actual)))
    import scipy.optimize

    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    return cost[rows, cols]
