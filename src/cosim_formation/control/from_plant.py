"""Linear models designed from a plant FMU: linearise about hover, map onto the 12 states.

:func:`cosim_formation.fmu.linearize.linearize_plant` gives the FMU's own linearisation
``dx = A x + B u``, ``y = C x + D u`` with its n states and the twelve interface outputs y
in the paper's state order. The controllers are designed on a 12-state model in the
coordinates y; this module makes it.

- n = 12 (LinearHover, Nonlinear, any plant whose states are its outputs): C is
  invertible and the change of coordinates y = C x is exact: ``A_y = C A C^-1``,
  ``B_y = C B``.
- n > 12 (HighFidelity: rotor speeds, body rates): complete the outputs with the state
  directions they do not see, ``xi = N x`` with N an orthonormal basis of the null space of
  C (for HighFidelity, exactly the four rotor speeds), so that ``[y; xi] = T x`` with
  ``T = [C; N]`` invertible, and residualise xi (singular perturbation): set
  ``d(xi)/dt = 0`` in the transformed system,

      A_y = A11 - A12 A22^-1 A21,   B_y = B1 - A12 A22^-1 B2.

  This keeps the steady-state gain of the plant exactly and neglects only the dynamics of
  the hidden states, which must be stable (A22 Hurwitz; for HighFidelity the motor lag,
  poles -1/tau_m). Truncating xi instead would lose the input path through the rotors.
  Which directions count as hidden depends on the FMU's state coordinates only through
  the orthogonal complement of C's rows; for states that are physical variables, as in
  our plants, these are the states the outputs do not involve.

Outputs that depend directly on the inputs (D != 0) have no 12-state model of this form
and are refused, as are outputs that are not independent (rank C < 12).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from cosim_formation.control.models import OUTPUT_MATRIX, LinearModel
from cosim_formation.control.properties import is_hurwitz
from cosim_formation.errors import ControlDesignError, CosimError, FMUError

#: Largest accepted |D| and |dx0| relative to the scale of the model's matrices.
RELATIVE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class ReducedModel:
    """A plant's hover linearisation on the twelve outputs, and how it was made.

    Attributes
    ----------
    A : numpy.ndarray
        Shape (12, 12), in the paper's state order.
    B : numpy.ndarray
        Shape (12, 4), inputs u1..u4.
    hidden_poles : numpy.ndarray
        Eigenvalues of A22, the residualised dynamics (n - 12,), complex.

    """

    A: np.ndarray
    B: np.ndarray
    hidden_poles: np.ndarray


def reduce_to_outputs(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, *,
                      where: str = "plant") -> ReducedModel:
    """Map a linearisation with n >= 12 states onto the coordinates of its 12 outputs.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        Shapes (n, n), (n, m), (12, n), (12, m).
    where : str
        Name used in error messages.

    Returns
    -------
    ReducedModel

    Raises
    ------
    ControlDesignError
        D is not zero, C has rank below 12, or the hidden dynamics are not Hurwitz.

    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (A, B, C, D))
    p, n = C.shape
    scale = max(1.0, np.abs(A).max(initial=0.0), np.abs(B).max(initial=0.0))
    if np.abs(D).max(initial=0.0) > RELATIVE_TOLERANCE * scale:
        raise ControlDesignError(
            f"{where}: D: expected outputs that do not depend directly on the inputs, "
            f"found |D| = {np.abs(D).max():.3g}")
    rank = np.linalg.matrix_rank(C)
    if rank < p:
        raise ControlDesignError(
            f"{where}: C: expected {p} independent outputs, found rank {rank} of {n} states")
    if n == p:
        C_inv = np.linalg.inv(C)
        return ReducedModel(A=C @ A @ C_inv, B=C @ B, hidden_poles=np.zeros(0, complex))
    N = scipy.linalg.null_space(C).T
    T = np.vstack([C, N])
    At = T @ A @ np.linalg.inv(T)
    Bt = T @ B
    A11, A12, A21, A22 = At[:p, :p], At[:p, p:], At[p:, :p], At[p:, p:]
    hidden = np.linalg.eigvals(A22)
    if not is_hurwitz(A22):
        raise ControlDesignError(
            f"{where}: the {n - p} states the outputs do not see must be stable to be "
            f"residualised; their poles are {np.round(hidden, 6).tolist()}")
    solved = np.linalg.solve(A22, np.hstack([A21, Bt[p:]]))
    A_y = A11 - A12 @ solved[:, :p]
    B_y = Bt[:p] - A12 @ solved[:, p:]
    return ReducedModel(A=A_y, B=B_y, hidden_poles=hidden)


def linear_model_from_plant(
    path: str | os.PathLike[str],
    *,
    start: Mapping[str, float] | None = None,
    method: str = "auto",
    mapping: object = None,
) -> LinearModel:
    """Linearise a plant FMU about hover into the 12-state model the designs take.

    The result goes to :func:`design_leader` and :func:`design_follower` like
    :func:`linear_model`'s.

    Parameters
    ----------
    path : path-like
        A plant FMU with a Model Exchange interface (FMI 2.0).
    start : mapping of str to float, optional
        Start values, e.g. ``{"m": 2.0}``.
    method : {"auto", "directional", "finite-differences"}
        How the FMU is differentiated; see
        :func:`cosim_formation.fmu.linearize.linearize_fmu`.
    mapping : PlantMap, optional
        The plant's own names, gains and offsets
        (:class:`cosim_formation.fmu.plant_map.PlantMap`).

    Returns
    -------
    LinearModel
        A (12, 12), B (12, 4) in the paper's state order; C (3, 12) selecting x, y, z.

    Raises
    ------
    ControlDesignError
        The plant is not at an equilibrium at hover, or its linearisation cannot be mapped
        onto the twelve outputs (see :func:`reduce_to_outputs`).
    FMUError
        The FMU cannot be loaded or lacks a name of the plant interface.

    """
    from cosim_formation.fmu.linearize import linearize_plant  # fmu/ imports fmpy

    cwd = os.getcwd()
    try:
        lin = linearize_plant(path, start=start, method=method,  # type: ignore[arg-type]
                              mapping=mapping)  # type: ignore[arg-type]
    except CosimError:
        raise
    except Exception as exc:  # fmpy raises plain exceptions for a broken binary
        os.chdir(cwd)  # fmpy changes into the binary's folder to load it, not back on error
        raise FMUError(f"plant {os.fspath(path)!r}: cannot be loaded to design from it: "
                       f"{exc}") from exc
    where = f"plant {os.fspath(path)!r}"
    scale = max(1.0, np.abs(lin.A).max(initial=0.0) * max(1.0, np.abs(lin.x0).max()))
    worst = int(np.argmax(np.abs(lin.dx0))) if lin.dx0.size else 0
    if lin.dx0.size and abs(lin.dx0[worst]) > RELATIVE_TOLERANCE * scale:
        raise ControlDesignError(
            f"{where}: not at an equilibrium at hover (u = 0, at rest): "
            f"der({lin.state_names[worst]}) = {lin.dx0[worst]:.6g}")
    reduced = reduce_to_outputs(lin.A, lin.B, lin.C, lin.D, where=where)
    return LinearModel(A=reduced.A, B=reduced.B, C=OUTPUT_MATRIX)
