"""The compiled step loop: many master steps per C call.

The master's plain loop (:meth:`Master._loop <cosim_formation.master.simulation.Master>`)
costs a few Python calls per block and step. When the blocks of a diagram offer C forms
(their :meth:`~cosim_formation.master.block.Block.kernels`: a block core, the same C file
as the block's FMU; a linear map; an FMU's own functions), the master instead runs
``loop.c``: the same Jacobi step (outputs in feedthrough order, the finite check and the
flight envelope, one recorded row every ``every`` steps, the updates with the inputs
held) over the master's own signal buffer and into the recorder's own rows. Blocks
without a kernel are called from Python in their place in the step (the C loop returns to
Python for each of their calls); observers it cannot do in C (wall-time budget, progress
bar) are called from Python at their period; a check that fails hands the step to Python,
where the observers raise their own messages, so a failing run stops at the same step,
with the same error and the same rows, as the plain loop, its tested reference.

This package knows nothing of the master's or the blocks' classes: the master
(:mod:`cosim_formation.master.engine`) asks the blocks for their kernels and chooses the
observers done in C, and :func:`compile_loop` builds the loop of what it is given.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cosim_formation.loop import library
from cosim_formation.loop.kernels import CoreKernel, Kernel
from cosim_formation.loop.runner import CompiledLoop

__all__ = ["CompiledLoop", "compile_loop"]


def compile_loop(master: Any, steps: list[tuple[Any, list[Kernel] | None]], *,
                 bounds: np.ndarray | None, python: list[Any],
                 watchers: Sequence[tuple[Any, CoreKernel]] = ()) -> CompiledLoop:
    """The compiled loop of a started master's blocks and their kernels.

    Parameters
    ----------
    master : Master
        Blocks started and observers started (``buffer``, ``step``, ``observers``,
        ``recorder``).
    steps : list of (Block, list of Kernel or None)
        Every block in the master's order and its kernels (None: called from Python).
    bounds : ndarray or None
        The bound of every buffer entry checked in C (None: no check).
    python : list of Observer
        The observers called from Python.
    watchers : list of (Observer, CoreKernel)
        The observers whose step runs in C (a block core advanced at every step they are
        due, after the checks).

    Raises
    ------
    CompileError
        The library cannot be built here (the master then takes its plain loop).

    """
    specs = [k.spec for _, kernels in steps if kernels for k in kernels
             if isinstance(k, CoreKernel)]
    specs += [k.spec for _, k in watchers]
    lib, prefixes = library.build(specs)
    return CompiledLoop(lib, prefixes, master, steps, bounds, python, list(watchers))
