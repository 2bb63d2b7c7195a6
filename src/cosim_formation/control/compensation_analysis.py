"""What delay compensation does to the closed loop, and to the formation error.

Two results, in continuous time (the co-simulation samples at h = 10 ms, far faster than
the loops):

- **Feed-forward.** A follower's estimate of the leader is ``X^ = P(a) X_L(t - a) + (terms
  in the command)`` for the age ``a``: a map of received signals only. In the augmented
  closed loop of the design (states ``[e_y, X_F, X_L]``) it replaces the leader's columns
  of the follower's rows by those columns times ``P``; the matrix stays block-triangular,
  so its 27 poles and the transfer from an input added to the follower's U to the tracking
  error (the paper's -18.4 dB) are those of the design, for every mode and age
  (:func:`compensated_closed_loop`). The delay itself lies on the same feed-forward path.
- **Frequency response** (:func:`formation_error_response`): from the leader's motion
  (driven by its command along one axis) to the formation error
  ``Y_F - Y_L`` for a delay ``a``, with ``X^`` per mode:

  - ``"none"``: ``e^{-s a} X_L``;
  - ``"velocity"``: ``e^{-s a} (I + a S) X_L`` (S moves the velocities into the positions);
  - ``"model"``: ``e^{-s a} (e^{A_L a} X_L + (Gamma_0(a) + s Gamma_1(a)) r)``, the leader's
    closed loop over the age with the command taken linear over it (the value and rate the
    leader sends);

  and ``Y^ = C X^`` into the integrator. The follower's loop is ``de = C_F X_F - Y^``,
  ``dX_F = A X_F + B U``, ``U = -K_I e - K_XF X_F - K_XL X^``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import scipy.linalg

from cosim_formation.control.compensation import MODES, POSITIONS, VELOCITIES
from cosim_formation.control.follower import FollowerDesign
from cosim_formation.control.leader import LeaderDesign


def leader_propagation(leader: LeaderDesign, age: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The leader's continuous closed loop over ``age`` with a command linear in time.

    ``X(t) = Phi X(t-a) + Gamma_0 r(t-a) + Gamma_1 dr/dt(t-a)`` for
    ``r(t-a+s) = r(t-a) + s dr/dt``, from one matrix exponential of
    ``[[A_L, B_L, 0], [0, 0, I], [0, 0, 0]] a``.

    Returns
    -------
    Phi : numpy.ndarray
        Shape (n, n).
    Gamma_0, Gamma_1 : numpy.ndarray
        Shapes (n, p).

    """
    n, p = leader.B_r.shape
    block = np.zeros((n + 2 * p, n + 2 * p))
    block[:n, :n], block[:n, n:n + p] = leader.A_cl, leader.B_r
    block[n:n + p, n + p:] = np.eye(p)
    F = scipy.linalg.expm(block * float(age))
    return F[:n, :n], F[:n, n:n + p], F[:n, n + p:]


def state_map(leader: LeaderDesign, mode: str, age: float) -> np.ndarray:
    """``P(a)``: the estimate's dependence on the received leader state, shape (n, n)."""
    n = leader.A_cl.shape[0]
    if mode == "none":
        return np.eye(n)
    if mode == "velocity":
        P = np.eye(n)
        P[list(POSITIONS), list(VELOCITIES)] = float(age)
        return P
    if mode == "model":
        return leader_propagation(leader, age)[0]
    raise ValueError(f"compensation mode {mode!r}; allowed {MODES}")


def compensated_closed_loop(design: FollowerDesign, mode: str, age: float) -> np.ndarray:
    """The augmented closed loop ``[e_y, X_F, X_L]`` with the estimate in the follower's law.

    The delay is left out (it lies on the same feed-forward path and adds no pole).

    Parameters
    ----------
    design : FollowerDesign
        The follower's design (its leader inside).
    mode : {"none", "velocity", "model"}
        The compensation.
    age : float
        Age of the leader's data, s.

    Returns
    -------
    numpy.ndarray
        Shape (N, N); equal to ``design.A_cl`` for ``"none"``.

    """
    aug = design.augmented
    p, n_f = aug.n_outputs, aug.n_follower
    A = np.array(design.A_cl, dtype=float)
    P = state_map(design.leader, mode, age)
    follower_rows = slice(0, p + n_f)
    leader_columns = slice(p + n_f, aug.size)
    A[follower_rows, leader_columns] = A[follower_rows, leader_columns] @ P
    return A


def formation_error_response(design: FollowerDesign, *, mode: str, delay: float,
                             omega: np.ndarray, axis: Literal[0, 1, 2] = 1
                             ) -> tuple[np.ndarray, np.ndarray]:
    """Frequency response from the leader's command on one axis to motion and error.

    Parameters
    ----------
    design : FollowerDesign
        The follower's design (its leader inside).
    mode : {"none", "velocity", "model"}
        The compensation.
    delay : float
        Age of the leader's data, s (>= 0).
    omega : numpy.ndarray
        Frequencies, rad/s, shape (k,).
    axis : {0, 1, 2}
        The command axis (x, y, z).

    Returns
    -------
    motion : numpy.ndarray
        The leader's position Y_L per unit command, shape (k, 3) complex.
    error : numpy.ndarray
        The formation error ``Y_F - Y_L`` per unit command, shape (k, 3) complex; its norm
        over the norm of ``motion`` is the error per metre of leader motion.

    """
    leader, model = design.leader, design.model
    n_l, p = leader.B_r.shape
    n_f = model.A.shape[0]
    K_I, K_XF, K_XL = design.K_I, design.K_XF, design.K_XL
    A_f = np.zeros((p + n_f, p + n_f))
    A_f[:p, p:] = model.C
    A_f[p:, :p] = -model.B @ K_I
    A_f[p:, p:] = model.A - model.B @ K_XF
    B_x = np.vstack([np.zeros((p, n_l)), -model.B @ K_XL])
    B_y = np.vstack([-np.eye(p), np.zeros((n_f, p))])
    P = state_map(leader, mode, delay)
    _, G0, G1 = leader_propagation(leader, delay)
    unit = np.zeros(p)
    unit[axis] = 1.0
    omega = np.asarray(omega, dtype=float)
    motion = np.empty((len(omega), p), dtype=complex)
    error = np.empty((len(omega), p), dtype=complex)
    for i, w in enumerate(omega):
        s = 1j * w
        x_l = np.linalg.solve(s * np.eye(n_l) - leader.A_cl, leader.B_r @ unit)
        x_hat = P @ x_l
        if mode == "model":
            x_hat = x_hat + (G0 + s * G1) @ unit
        x_hat = np.exp(-s * delay) * x_hat
        z = np.linalg.solve(s * np.eye(p + n_f) - A_f, B_x @ x_hat + B_y @ (leader.C @ x_hat))
        motion[i] = leader.C @ x_l
        error[i] = model.C @ z[p:] - motion[i]
    return motion, error


def error_gain(design: FollowerDesign, *, mode: str, delay: float, omega: np.ndarray,
               axis: Literal[0, 1, 2] = 1) -> np.ndarray:
    """``|formation error| / |leader motion|`` per frequency, shape (k,) (m per m)."""
    motion, error = formation_error_response(design, mode=mode, delay=delay, omega=omega,
                                             axis=axis)
    return np.linalg.norm(error, axis=1) / np.linalg.norm(motion, axis=1)


def compensation_summary(design: FollowerDesign, *, ages: tuple[float, ...] = (1.0, 3.0),
                         omega: tuple[float, ...] = (0.01, 0.1, 0.3, 1.0)) -> dict:
    """Both results for every mode, JSON-ready (the ``compensation`` part of analysis.json).

    Parameters
    ----------
    design : FollowerDesign
        The follower's design.
    ages : tuple of float
        Ages of the leader's data, s.
    omega : tuple of float
        Frequencies of the leader's motion, rad/s.

    Returns
    -------
    dict
        ``ages``, ``omega``, ``design_hinf_norm`` and per mode ``largest_pole_shift`` (the
        largest distance of the compensated loop's poles from the design's, over the
        ages), ``hinf_norm`` (U -> dY, per age) and ``error_per_motion`` (age ->
        |formation error| / |leader motion| along y, per frequency).

    """
    from cosim_formation.control.norms import hinf_norm
    from cosim_formation.control.properties import pole_errors

    aug = design.augmented
    poles = np.linalg.eigvals(design.A_cl)
    w = np.asarray(omega, dtype=float)
    modes = {}
    for mode in MODES:
        loops = [compensated_closed_loop(design, mode, a) for a in ages]
        modes[mode] = {
            "largest_pole_shift": max(float(pole_errors(np.linalg.eigvals(A), poles).max())
                                      for A in loops),
            "hinf_norm": [hinf_norm(A, aug.B, aug.C).norm for A in loops],
            "error_per_motion": {f"{a:g}": error_gain(design, mode=mode, delay=a,
                                                      omega=w).tolist() for a in ages},
        }
    return {"ages": list(ages), "omega": list(omega),
            "design_hinf_norm": hinf_norm(design.A_cl, aug.B, aug.C).norm,
            "modes": modes}
