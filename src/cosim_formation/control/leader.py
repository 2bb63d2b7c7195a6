"""The leader: its gain (pole placement) and tracking of the command r(t) (paper eq. 3).

The leader feeds back its state error to a reference state ``E r`` that holds the
command r (x, y, z in m) in the position entries and zero elsewhere:

    U = -K_L (X_L - E r),

so its closed loop, the reference model of eq. (3), is

    dX_L = A_L X_L + B_L r,   Y_L = C X_L,   A_L = A - B K_L,   B_L = B K_L E.

Because the positions are pure integrators (``A E = 0``), ``X_L = E r`` with ``U = 0``
is an equilibrium for any constant r, so a Hurwitz A_L tracks a step without error
(DC gain ``C (-A_L)^-1 B_L = I``).

K_L comes from one of :data:`LEADER_METHODS` (:func:`design_leader`): the per-axis
placement (default; unique, so the same on every library version), the Appendix's printed
gain, or python-control's Tits-Yang placement (one of many gains for repeated poles,
chosen by the scipy version).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from cosim_formation.control import _checks
from cosim_formation.control.axis_placement import place_per_axis
from cosim_formation.control.models import LinearModel
from cosim_formation.control.paper import (
    PAPER_LEADER_AXIS_POLES,
    PAPER_LEADER_GAIN,
    PAPER_LEADER_POLES,
)
from cosim_formation.control.properties import controllability_rank, is_hurwitz, pole_errors
from cosim_formation.errors import ControlDesignError

#: Largest accepted distance of a placed pole from the desired one, relative to the
#: largest |pole| (repeated poles are sensitive: the error grows like sqrt(eps)).
PLACEMENT_TOLERANCE = 1e-6

#: The leader design methods (see :func:`design_leader`).
LEADER_METHODS = ("per-axis", "appendix", "tits-yang")
#: The default: the only one of the three that places the Appendix's poles with a unique
#: gain, so that every stack flies the same leader.
DEFAULT_LEADER_METHOD = "per-axis"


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
    method : str
        How K was obtained: one of :data:`LEADER_METHODS`, or ``"gain"`` for a gain given
        to :func:`leader_from_gain`.

    """

    model: LinearModel
    K: np.ndarray
    A_cl: np.ndarray
    B_r: np.ndarray
    E: np.ndarray
    desired_poles: np.ndarray | None
    method: str = "gain"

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


def design_leader(model: LinearModel, *, poles: object = None,
                  method: str = DEFAULT_LEADER_METHOD) -> LeaderDesign:
    """Design the leader's gain by one of :data:`LEADER_METHODS`.

    - ``"per-axis"`` (default): the unique gain that places the poles chain by chain
      (:func:`~cosim_formation.control.axis_placement.place_per_axis`), the same on
      every numpy/scipy version;
    - ``"appendix"``: the paper's printed gain :data:`PAPER_LEADER_GAIN` (it places the
      Appendix's poles only to within 0.05);
    - ``"tits-yang"``: python-control ``place`` (scipy ``place_poles``, Tits-Yang). With
      repeated poles its answer is one of many gains and changes with the scipy version.

    Parameters
    ----------
    model : LinearModel
        The leader's plant, n states, m inputs.
    poles : array_like, optional
        Desired poles, shape (n,) complex, in conjugate pairs. For ``"per-axis"`` chain by
        chain (:data:`PAPER_LEADER_AXIS_POLES` by default); for ``"tits-yang"`` in any
        order, none repeated more than rank(B) times (:data:`PAPER_LEADER_POLES` by
        default); not allowed with ``"appendix"``.
    method : str, optional
        One of :data:`LEADER_METHODS`.

    Returns
    -------
    LeaderDesign

    Raises
    ------
    ControlDesignError
        On an unknown method, a wrong number of poles, poles given to ``"appendix"``, an
        uncontrollable pair, poles not in the open left half plane (the leader must be
        Hurwitz to serve as the followers' reference model), or a model that the method
        cannot handle (see :func:`~cosim_formation.control.axis_placement.place_per_axis`;
        for ``"tits-yang"`` a pole repeated more than rank(B) times).

    """
    if method not in LEADER_METHODS:
        raise ControlDesignError(
            f"leader method: expected one of {', '.join(LEADER_METHODS)}, found {method!r}")
    if method == "appendix":
        if poles is not None:
            raise ControlDesignError(
                "leader method 'appendix' flies the paper's printed gain: leader poles "
                "cannot be set with it")
        # the poles it was printed for: the analysis measures how far it lands from them
        return replace(leader_from_gain(model, PAPER_LEADER_GAIN), method=method,
                       desired_poles=PAPER_LEADER_POLES)
    default = PAPER_LEADER_AXIS_POLES if method == "per-axis" else PAPER_LEADER_POLES
    desired = _checks.poles("leader poles", default if poles is None else poles,
                            model.n_states)
    if not np.all(desired.real < 0.0):
        raise ControlDesignError(
            "leader poles: expected all in the open left half plane (Re < 0), found "
            f"{desired[desired.real >= 0.0]}")
    rank = controllability_rank(model.A, model.B)
    if rank < model.n_states:
        raise ControlDesignError(
            f"leader (A, B): expected a controllable pair (controllability rank "
            f"{model.n_states}), found rank {rank}")
    if method == "per-axis":
        K = place_per_axis(model.A, model.B, desired)
    else:
        K = _tits_yang(model, desired)
    error = pole_errors(np.linalg.eigvals(model.A - model.B @ K), desired).max()
    if error > PLACEMENT_TOLERANCE * max(np.abs(desired).max(), 1.0):
        raise ControlDesignError(
            f"leader pole placement: poles placed only within {error:.3g} of the desired "
            f"ones (ill-conditioned pole set)")
    return replace(_closed_loop(model, K, desired=desired), method=method)


def _tits_yang(model: LinearModel, desired: np.ndarray) -> np.ndarray:
    rank_b = int(np.linalg.matrix_rank(model.B))
    values, counts = np.unique(np.round(desired, 12), return_counts=True)
    if np.max(counts) > rank_b:
        raise ControlDesignError(
            f"leader poles: a pole may repeat at most rank(B) = {rank_b} times, found "
            f"{values[np.argmax(counts)]} {np.max(counts)} times")
    import control as ct  # python-control only when designing (it takes ~1 s to import)

    try:
        with warnings.catch_warnings():
            # Tits-Yang may stop its robustness iterations early; accuracy is checked after.
            warnings.filterwarnings("ignore", message="Convergence was not reached")
            return np.asarray(ct.place(model.A, model.B, desired))
    except ValueError as exc:
        raise ControlDesignError(f"leader pole placement failed: {exc}") from exc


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
    B_r = model.B @ K @ E
    for array in (K, A_cl, B_r):
        array.setflags(write=False)
    return LeaderDesign(model=model, K=K, A_cl=A_cl, B_r=B_r, E=E, desired_poles=desired)
