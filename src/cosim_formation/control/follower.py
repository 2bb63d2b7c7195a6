"""The followers' LQR-PI controller (paper eqs. 5-21).

The augmented state is ``X~ = [e_y (p), X_F (n_F), X_L (n_L)]`` (27 states for the
quadcopters), where e_y integrates the tracking error ``Y_F - Y_L - d`` (d the desired
separation of this follower from the leader, m) and X_L follows the leader's closed
loop (eq. 3). Eqs. (10)-(12):

    dX~ = A~ X~ + B~ U + B~_r r,        dY = C~ X~,

    A~ = [[0, C_F, -C_L],     B~ = [[0  ],    B~_r = [[0  ],    C~ = [0, C_F, -C_L].
          [0, A_F,  0  ],           [B_F],            [0  ],
          [0, 0,    A_L]]           [0  ]]            [B_L]]

LQR on (A~, B~) with weights Q (27x27) and R (4x4) gives ``K = R^-1 B~^T P``, split as
``K = [K_I, K_XF, K_XL]`` (columns p, n_F, n_L). The paper designs it in differentiated
coordinates (eq. 13, same matrices) and integrates the law back to eq. (21); with the
separation d it reads

    U = -K_I e_y - K_XF (X_F - E d) - K_XL X_L.

The leader block of A~ cannot be moved by U; the pair is stabilisable because A_L is
Hurwitz.

python-control's ``lqr`` (scipy's ``solve_continuous_are``) gives P; a Newton step with
residuals computed in twice the working precision then takes it to the last bit
(:func:`cosim_formation.control.riccati.refine_riccati`), so that K no longer depends on
the BLAS kernel the CPU runs (``docs/reproducibility.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim_formation.control import _checks
from cosim_formation.control.leader import LeaderDesign
from cosim_formation.control.models import LinearModel
from cosim_formation.control.paper import PAPER_Q, PAPER_R
from cosim_formation.control.properties import is_hurwitz, uncontrollable_unstable_modes
from cosim_formation.control.riccati import refine_riccati
from cosim_formation.errors import ControlDesignError


@dataclass(frozen=True)
class AugmentedSystem:
    """The open-loop augmented system of eq. (12), before the feedback is chosen.

    Attributes
    ----------
    A : numpy.ndarray
        A~, shape (N, N) with N = p + n_F + n_L.
    B : numpy.ndarray
        B~ (control input U), shape (N, m).
    B_r : numpy.ndarray
        B~_r (leader command r), shape (N, p).
    C : numpy.ndarray
        C~ (tracking error dY = Y_F - Y_L), shape (p, N).
    n_outputs, n_follower, n_leader : int
        Block sizes p, n_F, n_L.

    """

    A: np.ndarray
    B: np.ndarray
    B_r: np.ndarray
    C: np.ndarray
    n_outputs: int
    n_follower: int
    n_leader: int

    @property
    def size(self) -> int:
        """Number of augmented states N."""
        return self.A.shape[0]


@dataclass(frozen=True)
class FollowerDesign:
    """An LQR-PI follower controller.

    Attributes
    ----------
    model : LinearModel
        The follower's plant.
    leader : LeaderDesign
        The leader's closed loop it follows.
    augmented : AugmentedSystem
        A~, B~, B~_r, C~.
    Q, R : numpy.ndarray
        LQR weights, shapes (N, N) and (m, m).
    P : numpy.ndarray
        Stabilising solution of the Riccati equation (15), shape (N, N), refined by
        Newton steps (:func:`cosim_formation.control.riccati.refine_riccati`).
    K : numpy.ndarray
        LQR-PI gain ``R^-1 B~^T P``, shape (m, N).
    E : numpy.ndarray
        Embedding of the separation d into the follower state, shape (n_F, p).

    """

    model: LinearModel
    leader: LeaderDesign
    augmented: AugmentedSystem
    Q: np.ndarray
    R: np.ndarray
    P: np.ndarray
    K: np.ndarray
    E: np.ndarray

    @property
    def K_I(self) -> np.ndarray:
        """Gain on the integrated tracking error e_y, shape (m, p)."""
        return self.K[:, : self.augmented.n_outputs]

    @property
    def K_XF(self) -> np.ndarray:
        """Gain on the follower state X_F, shape (m, n_F)."""
        p, n_f = self.augmented.n_outputs, self.augmented.n_follower
        return self.K[:, p : p + n_f]

    @property
    def K_XL(self) -> np.ndarray:
        """Gain on the leader state X_L, shape (m, n_L)."""
        p, n_f = self.augmented.n_outputs, self.augmented.n_follower
        return self.K[:, p + n_f :]

    @property
    def A_cl(self) -> np.ndarray:
        """Closed-loop augmented matrix ``A~ - B~ K`` (Definition 1), shape (N, N)."""
        return self.augmented.A - self.augmented.B @ self.K


def augment(follower: LinearModel, leader: LeaderDesign) -> AugmentedSystem:
    """Assemble the augmented open loop of eqs. (5)-(12).

    Parameters
    ----------
    follower : LinearModel
        The follower's plant, n_F states, m inputs, p outputs.
    leader : LeaderDesign
        The leader's closed loop, n_L states, the same p outputs.

    Returns
    -------
    AugmentedSystem

    Raises
    ------
    ControlDesignError
        If leader and follower have different numbers of outputs.

    """
    p, n_f, n_l = follower.n_outputs, follower.n_states, leader.model.n_states
    if leader.C.shape[0] != p:
        raise ControlDesignError(
            f"C_L: expected {p} outputs like the follower's C_F, found {leader.C.shape[0]}")
    N = p + n_f + n_l
    A = np.zeros((N, N))
    A[:p, p : p + n_f] = follower.C
    A[:p, p + n_f :] = -leader.C
    A[p : p + n_f, p : p + n_f] = follower.A
    A[p + n_f :, p + n_f :] = leader.A_cl
    B = np.zeros((N, follower.n_inputs))
    B[p : p + n_f] = follower.B
    B_r = np.zeros((N, leader.B_r.shape[1]))
    B_r[p + n_f :] = leader.B_r
    C = A[:p].copy()
    for array in (A, B, B_r, C):
        array.setflags(write=False)
    return AugmentedSystem(A=A, B=B, B_r=B_r, C=C, n_outputs=p, n_follower=n_f, n_leader=n_l)


def design_follower(
    follower: LinearModel,
    leader: LeaderDesign,
    *,
    Q: object = PAPER_Q,
    R: object = PAPER_R,
) -> FollowerDesign:
    """Design the LQR-PI follower controller (eqs. 14-18).

    Parameters
    ----------
    follower : LinearModel
        The follower's plant, n_F states, m inputs, p outputs.
    leader : LeaderDesign
        The leader's closed loop (its A_L must be Hurwitz).
    Q : array_like, optional
        State weight, shape (N,) diagonal or (N, N), N = p + n_F + n_L, positive
        semi-definite. The paper's by default.
    R : array_like, optional
        Input weight, shape (m,) diagonal or (m, m), positive definite.

    Returns
    -------
    FollowerDesign

    Raises
    ------
    ControlDesignError
        On a wrong size of Q or R, R not positive definite, a pair (A~, B~) that is not
        stabilisable, or a Riccati equation without a stabilising solution.

    Notes
    -----
    P is python-control's ``lqr`` solution followed by
    :func:`~cosim_formation.control.riccati.refine_riccati`: Newton steps whose residuals
    are computed in twice the working precision, so that P and K are the same to the last
    bit whichever BLAS kernel the CPU runs (measured: ``docs/reproducibility.md``).

    """
    aug = augment(follower, leader)
    Q = _checks.weight("Q", Q, aug.size, definite=False)
    R = _checks.weight("R", R, follower.n_inputs, definite=True)
    bad = uncontrollable_unstable_modes(np.asarray(aug.A), np.asarray(aug.B))
    if bad.size:
        raise ControlDesignError(
            f"(A~, B~): expected a stabilisable pair, found uncontrollable modes with "
            f"Re >= 0 at {np.array2string(bad, precision=4)}")
    import control as ct  # python-control only when designing (it takes ~1 s to import)

    try:
        K, P, _ = ct.lqr(aug.A, aug.B, Q, R)
    except (ValueError, np.linalg.LinAlgError, ct.ControlArgument) as exc:
        raise ControlDesignError(f"LQR on (A~, B~, Q, R) failed: {exc}") from exc
    if not is_hurwitz(aug.A - aug.B @ np.asarray(K)):
        raise ControlDesignError(
            "A~ - B~ K: the Riccati solution is not stabilising (is (Q, A~) detectable?)")
    refined = refine_riccati(aug.A, aug.B, Q, R, P)
    K, P = refined.K, refined.P
    for array in (K, P, Q, R):
        array.setflags(write=False)
    return FollowerDesign(model=follower, leader=leader, augmented=aug, Q=Q, R=R, P=P,
                          K=K, E=follower.output_embedding())


def riccati_residual(design: FollowerDesign) -> float:
    """Return the largest entry of ``A~^T P + P A~ + Q - P B~ R^-1 B~^T P`` (eq. 15), absolute.

    Parameters
    ----------
    design : FollowerDesign
        The follower controller.

    Returns
    -------
    float
        Zero for an exact solution; compare with the size of Q.

    """
    A, B, P = design.augmented.A, design.augmented.B, design.P
    import scipy.linalg

    residual = A.T @ P + P @ A + design.Q - P @ B @ scipy.linalg.solve(design.R, B.T @ P)
    return float(np.abs(residual).max())


def follower_control(
    design: FollowerDesign,
    *,
    e_y: np.ndarray,
    x_f: np.ndarray,
    x_l: np.ndarray,
    separation: np.ndarray,
) -> np.ndarray:
    """LQR-PI control law, eq. (21): ``U = -K_I e_y - K_XF (X_F - E d) - K_XL X_L``.

    All arguments broadcast over leading axes, so n followers can be evaluated at once.

    Parameters
    ----------
    design : FollowerDesign
        The follower controller.
    e_y : numpy.ndarray
        Integral of ``Y_F - Y_L - d``, m*s, shape (..., p).
    x_f : numpy.ndarray
        Follower state, shape (..., n_F).
    x_l : numpy.ndarray
        Leader state as received, shape (..., n_L).
    separation : numpy.ndarray
        Desired separation d of the follower from the leader (x, y, z), m,
        shape (..., p).

    Returns
    -------
    numpy.ndarray
        Control input U, shape (..., m).

    """
    shifted = np.asarray(x_f, dtype=float) - np.asarray(separation, dtype=float) @ design.E.T
    return -(np.asarray(e_y, dtype=float) @ design.K_I.T
             + shifted @ design.K_XF.T
             + np.asarray(x_l, dtype=float) @ design.K_XL.T)
