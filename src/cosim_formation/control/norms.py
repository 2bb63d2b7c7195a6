"""System and matrix norms: singular values over frequency and the H-infinity norm.

The H-infinity norm uses the Hamiltonian two-step algorithm of Bruinsma and Steinbuch
(1990), the refinement of Boyd and Balakrishnan's bisection: for a stable system and a
level gamma above sigma_max(D), gamma is a singular value of G(jw) exactly when jw is an
eigenvalue of the Hamiltonian H(gamma). Starting from a lower bound (evaluated singular
values), each step raises gamma to the peak over the midpoints of the imaginary-axis
eigenvalues of H((1 + 2 tol) gamma); it stops when H has none, so the true norm lies in
``[gamma, (1 + 2 tol) gamma]``. A bounded scalar optimisation polishes the peak.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from cosim_formation.errors import ControlDesignError


@dataclass(frozen=True)
class HinfNorm:
    """The H-infinity norm of a stable system.

    Attributes
    ----------
    norm : float
        ``sup_w sigma_max(G(jw))``, absolute (inf for an unstable system).
    peak_frequency : float
        Frequency w of the peak, rad/s (0 for a peak at DC; inf when the sup is
        approached as w grows, as for ``sigma_max(D)``).
    upper_bound : float
        Certified upper bound: H((upper_bound)) has no imaginary eigenvalues.

    """

    norm: float
    peak_frequency: float
    upper_bound: float

    @property
    def db(self) -> float:
        """The norm in dB, ``20 log10(norm)``."""
        return float(20.0 * np.log10(self.norm))


def frequency_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray | None,
                       omega: np.ndarray) -> np.ndarray:
    """Evaluate ``G(jw) = C (jw I - A)^-1 B + D`` on a grid.

    Parameters
    ----------
    A, B, C : numpy.ndarray
        Shapes (n, n), (n, m), (p, n).
    D : numpy.ndarray or None
        Shape (p, m); None for zero.
    omega : numpy.ndarray
        Frequencies, rad/s, shape (k,).

    Returns
    -------
    numpy.ndarray
        Complex, shape (k, p, m).

    """
    # Hessenberg form keeps each solve cheap and accurate for large k.
    H, Z = scipy.linalg.hessenberg(np.asarray(A, dtype=float), calc_q=True)
    Bz, Cz = Z.T @ B, C @ Z
    n = A.shape[0]
    out = np.empty((len(omega), C.shape[0], B.shape[1]), dtype=complex)
    for k, w in enumerate(np.atleast_1d(omega)):
        out[k] = Cz @ np.linalg.solve(1j * w * np.eye(n) - H, Bz)
    if D is not None:
        out += D
    return out


def singular_values(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray | None,
                    omega: np.ndarray) -> np.ndarray:
    """Singular values of ``G(jw)`` over frequency (a sigma plot's data).

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        State-space matrices as for :func:`frequency_response`.
    omega : numpy.ndarray
        Frequencies, rad/s, shape (k,).

    Returns
    -------
    numpy.ndarray
        Shape (k, min(p, m)), each row in decreasing order, absolute.

    """
    return np.linalg.svd(frequency_response(A, B, C, D, omega), compute_uv=False)


def matrix_inf_norm(M: np.ndarray) -> float:
    """Matrix infinity norm: the largest absolute row sum, ``max_i sum_j |M_ij|``.

    Parameters
    ----------
    M : numpy.ndarray
        Shape (p, m).

    Returns
    -------
    float

    """
    return float(np.linalg.norm(np.asarray(M, dtype=float), ord=np.inf))


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray | None = None,
              *, tol: float = 1e-8, max_iter: int = 100) -> HinfNorm:
    """H-infinity norm of ``(A, B, C, D)`` and the frequency where it peaks.

    Parameters
    ----------
    A, B, C : numpy.ndarray
        Shapes (n, n), (n, m), (p, n).
    D : numpy.ndarray, optional
        Shape (p, m); zero by default.
    tol : float, optional
        Relative accuracy of the norm.
    max_iter : int, optional
        Iteration limit of the Hamiltonian steps.

    Returns
    -------
    HinfNorm
        ``norm = inf`` if A has an eigenvalue with Re >= 0.

    Raises
    ------
    ControlDesignError
        On inconsistent sizes or no convergence.

    """
    A, B, C = (np.asarray(M, dtype=float) for M in (A, B, C))
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    D = np.zeros((p, m)) if D is None else np.asarray(D, dtype=float)
    if A.shape != (n, n) or B.shape != (n, m) or C.shape != (p, n) or D.shape != (p, m):
        raise ControlDesignError(
            f"hinf_norm: inconsistent sizes A {A.shape}, B {B.shape}, C {C.shape}, "
            f"D {D.shape}")
    poles = np.linalg.eigvals(A)
    if np.any(poles.real >= 0.0):
        return HinfNorm(norm=float("inf"), peak_frequency=float("nan"),
                        upper_bound=float("inf"))

    def sigma_max(w: float) -> float:
        return float(np.linalg.svd(frequency_response(A, B, C, D, np.array([w]))[0],
                                   compute_uv=False)[0])

    # Lower bound from DC, the mode with the largest |Im/Re| ratio, and infinity.
    candidates = [0.0, float(np.abs(poles).max())]
    lightest = poles[np.argmax(np.abs(poles.imag / poles.real))]
    candidates.append(float(abs(lightest)))
    gamma, peak = max((sigma_max(w), w) for w in candidates)
    sigma_d = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
    if sigma_d > gamma:
        gamma, peak = sigma_d, float("inf")
    if gamma == 0.0:
        return HinfNorm(norm=0.0, peak_frequency=0.0, upper_bound=0.0)
    for _ in range(max_iter):
        level = (1.0 + 2.0 * tol) * gamma
        omegas = _imaginary_crossings(A, B, C, D, level)
        if omegas.size == 0:
            peak, gamma = _polish(sigma_max, peak, gamma)
            return HinfNorm(norm=gamma, peak_frequency=peak, upper_bound=max(level, gamma))
        mids = 0.5 * (omegas[:-1] + omegas[1:]) if omegas.size > 1 else omegas
        values = [sigma_max(w) for w in mids]
        best = int(np.argmax(values))
        if values[best] > gamma:
            gamma, peak = values[best], float(mids[best])
        else:
            # Crossings at the current level only (rounding): the peak is found.
            peak, gamma = _polish(sigma_max, peak, gamma)
            return HinfNorm(norm=gamma, peak_frequency=peak, upper_bound=level)
    raise ControlDesignError(f"hinf_norm: no convergence in {max_iter} iterations")


def _imaginary_crossings(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                         gamma: float) -> np.ndarray:
    """Non-negative frequencies w where gamma is a singular value of G(jw), sorted."""
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - gamma**2 * np.eye(m)
    S = D @ D.T - gamma**2 * np.eye(p)
    Ah = A - B @ np.linalg.solve(R, D.T @ C)
    H = np.block([
        [Ah, -gamma * B @ np.linalg.solve(R, B.T)],
        [gamma * C.T @ np.linalg.solve(S, C), -Ah.T],
    ])
    eig = np.linalg.eigvals(H)
    scale = max(np.abs(eig).max(), 1.0)
    on_axis = eig[np.abs(eig.real) <= 1e-7 * scale]
    return np.unique(np.round(np.abs(on_axis.imag), 12))


def _polish(sigma_max: Callable[[float], float], peak: float, gamma: float) -> tuple[float, float]:
    """Refine a peak by bounded maximisation in log-frequency around it."""
    if not np.isfinite(peak) or peak <= 0.0:
        return peak, gamma
    log_w = np.log(peak)
    result = scipy.optimize.minimize_scalar(
        lambda lw: -sigma_max(float(np.exp(lw))), bounds=(log_w - 0.05, log_w + 0.05),
        method="bounded", options={"xatol": 1e-10})
    if -result.fun > gamma:
        return float(np.exp(result.x)), float(-result.fun)
    return peak, gamma
