"""The result of a linearisation, whichever interface of the FMU gave it.

:func:`~cosim_formation.fmu.linearize.linearize_fmu` (Model Exchange) and
:func:`~cosim_formation.fmu.linearize_cs.linearize_plant_cs` (Co-Simulation) both return a
:class:`Linearization`; it is importable from :mod:`cosim_formation.fmu.linearize` as well.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Linearization:
    """An FMU's linearisation ``d(dx) = A dx + B du``, ``dy = C dx + D du`` at a point.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        Shapes (n, n), (n, m), (p, n), (p, m), in the FMU's SI units.
    state_names, input_names, output_names : tuple of str
        Names of the n states, m inputs and p outputs.
    x0, u0, y0 : numpy.ndarray
        The operating point: states (n,), inputs (m,), outputs (p,).
    dx0 : numpy.ndarray
        The state derivatives there (n,); zero at an equilibrium.
    method : str
        How the matrices were obtained: ``"directional"`` or ``"finite-differences"``
        (Model Exchange), ``"cs-finite-differences"`` (Co-Simulation).

    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    dx0: np.ndarray
    method: str
