"""The parameters of the controller FMUs, written from the designs of ``cosim_formation.control``.

The Modelica blocks ``QuadcopterFormation.Controllers.LeaderStateFeedback`` and
``...FollowerLQRPI`` carry their gains as array parameters whose FMU variables are named
``K[i,j]`` (1-based, row i = u_i, column j = a state or an error in the plant interface's
order), ``K_I[i,j]``, ``K_XF[i,j]`` and ``K_XL[i,j]``. These functions turn a design into
those start values, for an FMU block, an SSP parameter set or any FMI tool.
"""

from __future__ import annotations

import numpy as np

from cosim_formation.control.follower import FollowerDesign
from cosim_formation.control.leader import LeaderDesign
from cosim_formation.errors import ExportError

#: Model identifiers (and FMU file stems) of the two controller blocks.
LEADER_CONTROLLER = "LeaderStateFeedback"
FOLLOWER_CONTROLLER = "FollowerLQRPI"


def matrix_parameters(name: str, matrix: np.ndarray, *, shape: tuple[int, int]
                      ) -> dict[str, float]:
    """``{"name[i,j]": matrix[i-1, j-1]}`` for a matrix of ``shape``.

    Raises
    ------
    ExportError
        When the matrix has another shape or a value that is not finite.

    """
    values = np.asarray(matrix, dtype=float)
    if values.shape != shape:
        raise ExportError(f"gain {name}: expected shape {shape}, got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ExportError(f"gain {name}: has values that are not finite")
    rows, cols = shape
    return {f"{name}[{i + 1},{j + 1}]": float(values[i, j])
            for i in range(rows) for j in range(cols)}


def leader_parameters(design: LeaderDesign) -> dict[str, float]:
    """Start values of ``LeaderStateFeedback`` for ``design``: the 4x12 gain ``K``."""
    return matrix_parameters("K", design.K, shape=(4, 12))


def follower_parameters(design: FollowerDesign) -> dict[str, float]:
    """Start values of ``FollowerLQRPI``: ``K_I`` (4x3), ``K_XF`` and ``K_XL`` (4x12)."""
    return {
        **matrix_parameters("K_I", design.K_I, shape=(4, 3)),
        **matrix_parameters("K_XF", design.K_XF, shape=(4, 12)),
        **matrix_parameters("K_XL", design.K_XL, shape=(4, 12)),
    }
