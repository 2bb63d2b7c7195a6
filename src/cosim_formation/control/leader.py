"""The leader: pole placement and tracking of the command r(t) (paper eq. 3).

The leader feeds back its state error to a reference state ``E r`` that holds the
command r (x, y, z in m) in the position entries and zero elsewhere:

    U = -K_L (X_L - E r),

so its closed loop, the reference model of eq. (3), is

    dX_L = A_L X_L + B_L r,   Y_L = C X_L,   A_L = A - B K_L,   B_L = B K_L E.

Because the positions are pure integrators (``A E = 0``), ``X_L = E r`` with ``U = 0``
is an equilibrium for any constant r, so a Hurwitz A_L tracks a step without error
(DC gain ``C (-A_L)^-1 B_L = I``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from cosim_formation.control import _checks
from cosim_formation.control.models import LinearModel
from cosim_formation.control.paper import PAPER_LEADER_POLES
from cosim_formation.control.properties import controllability_rank, is_hurwitz, pole_errors
from cosim_formation.errors import ControlDesignError

#: Largest accepted distance of a placed pole from the desired one, relative to the
#: largest |pole| (repeated poles are sensitive: the error grows like sqrt(eps)).
PLACEMENT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class LeaderDesign:
    """A leader controller and its closed loop.

    Attributes
    ----------
    model : LinearModel
        The leader's plant.
    K : numpy.ndarray
        State-feedback gain K_L, shape (m, n).
    A_cl : numpy.ndarray
        Closed-loop state matrix ``A - B K_L``, shape (n, n).
    B_r : numpy.ndarray
        Command input matrix ``B K_L E``, shape (n, p).
    E : numpy.ndarray
        Embedding of r into the state, shape (n, p).
    desired_poles : numpy.ndarray or None
        The poles asked for, shape (n,) complex; None for a given gain.

    """

    model: LinearModel
    K: np.ndarray
    A_cl: np.ndarray
    B_r: np.ndarray
    E: np.ndarray
    desired_poles: np.ndarray | None

    @property
    def C(self) -> np.ndarray:
        """Performance output matrix C_L, shape (p, n)."""
        return self.model.C

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of A_cl, shape (n,) complex, sorted by real part then imaginary."""
        return np.sort_complex(np.linalg.eigvals(self.A_cl))


def leader_from_gain(model: LinearModel, gain: object) -> LeaderDesign:
    """Build the leader's closed loop for a given gain (e.g. the paper's printed one).

    Parameters
    ----------
    model : LinearModel
        The leader's plant, n states, m inputs.
    gain : array_like
        K_L, shape (m, n).

    Returns
    -------
    LeaderDesign
        With ``desired_poles`` None.

    Raises
    ------
    ControlDesignError
        If the gain has the wrong size.

    """
    K = _checks.matrix("K_L", gain, (model.n_inputs, model.n_states))
    return _closed_loop(model, K, desired=None)


def design_leader(model: LinearModel, *, poles: object = PAPER_LEADER_POLES) -> LeaderDesign:
    """Place the leader's closed-loop poles (python-control ``place``, Tits-Yang).

    Parameters
    ----------
    model : LinearModel
        The leader's plant, n states, m inputs.
    poles : array_like, optional
        Desired poles, shape (n,) complex, in conjugate pairs; no pole may repeat more
        than rank(B) times. The paper's Appendix by default.

    Returns
    -------
    LeaderDesign

    Raises
    ------
    ControlDesignError
        On a wrong number of poles, a pole repeated more than rank(B) times, an
        uncontrollable pair, or poles not in the open left half plane (the leader must
        be Hurwitz to serve as the followers' reference model).

    """
    desired = _checks.poles("leader poles", poles, model.n_states)
    if not np.all(desired.real < 0.0):
        raise ControlDesignError(
            "leader poles: expected all in the open left half plane (Re < 0), found "
            f"{desired[desired.real >= 0.0]}")
    rank_b = int(np.linalg.matrix_rank(model.B))
    values, counts = np.unique(np.round(desired, 12), return_counts=True)
    if counts.max() > rank_b:
        raise ControlDesignError(
            f"leader poles: a pole may repeat at most rank(B) = {rank_b} times, found "
            f"{values[counts.argmax()]} {counts.max()} times")
    rank = controllability_rank(model.A, model.B)
    if rank < model.n_states:
        raise ControlDesignError(
            f"leader (A, B): expected a controllable pair (controllability rank "
            f"{model.n_states}), found rank {rank}")
    import control as ct  # python-control only when designing (it takes ~1 s to import)

    try:
        with warnings.catch_warnings():
            # Tits-Yang may stop its robustness iterations early; accuracy is checked below.
            warnings.filterwarnings("ignore", message="Convergence was not reached")
            K = np.asarray(ct.place(model.A, model.B, desired))
    except ValueError as exc:
        raise ControlDesignError(f"leader pole placement failed: {exc}") from exc
    error = pole_errors(np.linalg.eigvals(model.A - model.B @ K), desired).max()
    if error > PLACEMENT_TOLERANCE * max(np.abs(desired).max(), 1.0):
        raise ControlDesignError(
            f"leader pole placement: poles placed only within {error:.3g} of the desired "
            f"ones (ill-conditioned pole set)")
    return _closed_loop(model, K, desired=desired)


def leader_control(design: LeaderDesign, *, x: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Leader control law ``U = -K_L (X - E r)``.

    Parameters
    ----------
    design : LeaderDesign
        The leader controller.
    x : numpy.ndarray
        Leader state, shape (..., n).
    r : numpy.ndarray
        Command (x, y, z) in m, shape (..., p).

    Returns
    -------
    numpy.ndarray
        Control input, shape (..., m).

    """
    error = np.asarray(x, dtype=float) - np.asarray(r, dtype=float) @ design.E.T
    return -error @ design.K.T


def _closed_loop(model: LinearModel, K: np.ndarray, *, desired: np.ndarray | None
                 ) -> LeaderDesign:
    E = model.output_embedding()
    A_cl = model.A - model.B @ K
    if not is_hurwitz(A_cl):
        raise ControlDesignError(
            "leader A - B K_L: expected a Hurwitz matrix, found eigenvalues with Re >= 0")
    for array in (K, A_cl):
        array.setflags(write=False)
    B_r = model.B @ K @ E
    B_r.setflags(write=False)
    return LeaderDesign(model=model, K=K, A_cl=A_cl, B_r=B_r, E=E, desired_poles=desired)
