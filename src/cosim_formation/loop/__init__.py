"""The compiled step loop: many master steps per C call.

The master's plain loop (:meth:`Master._loop <cosim_formation.master.simulation.Master>`)
costs a few Python calls per block and step. When the blocks of a diagram offer C
kernels (:mod:`~cosim_formation.loop.kernels`: FMUs through their function
pointers, linear controllers, mixers, disturbances, command and formation sources, the
channel through the channel FMU's core), the master instead runs ``loop.c``: the same
Jacobi step (outputs in feedthrough order, the finite check and the flight envelope, one
recorded row every ``every`` steps, the updates with the inputs held), for chunks of
steps per call, over the master's own signal buffer and into the recorder's own rows.
Blocks without a kernel are called from Python in their place in the step (a hybrid
loop: the C loop returns to Python for each of their calls); observers it cannot do in C
(wall-time budget, progress bar) are called from Python at their period; a check that
fails hands the step to Python, where the observers raise their own messages, so a failing
run stops at the same step, with the same error and the same rows, as the plain loop.

:func:`prepare` returns None, and the master takes its plain loop, when the loop is off
(``COSIM_FORMATION_LOOP=off``), the algorithm is Gauss-Seidel, more than half of the
blocks have no kernel (the model prediction, an FMU with direct feedthrough, a block with
ports of other types than float64, any other kind), a port of another type is recorded,
an observer in Python runs at every step, or the library cannot be compiled. The plain
loop is the tested reference of this one.
"""

from __future__ import annotations

import os
from typing import Any

from cosim_formation.blocks.channel import Channel
from cosim_formation.loop.channel import ChannelKernel, channel_kernel, core_source
from cosim_formation.loop.kernels import Slots, kernel_of
from cosim_formation.master.observers import FiniteCheck, Observer

#: environment variable: "off" keeps the master's plain loop
ENV = "COSIM_FORMATION_LOOP"

__all__ = ["ENV", "enabled", "prepare"]


def enabled() -> bool:
    """False when ``COSIM_FORMATION_LOOP=off`` (or ``0``)."""
    return os.environ.get(ENV, "").strip().lower() not in ("off", "0")


def _split_observers(master: Any) -> tuple[list[Observer], list[Observer]] | None:
    """(checks done in C, observers called from Python), or None when it cannot be done."""
    checks: list[Observer] = []
    python: list[Observer] = []
    for observer in master.observers:
        if observer is master.recorder or not observer.period:
            continue
        if isinstance(observer, FiniteCheck) and type(observer).step is FiniteCheck.step:
            if python:  # a check after a Python observer: the order would change
                return None
            checks.append(observer)
        elif observer.period == 1:
            return None
        else:
            python.append(observer)
    return checks, python


def prepare(master: Any) -> Any:
    """The compiled loop of a started master, or None (the plain loop runs).

    Parameters
    ----------
    master : Master
        Blocks started and observers started.

    Returns
    -------
    CompiledLoop or None

    """
    if not enabled() or master.algorithm != "jacobi" or master.recorder.records_typed:
        return None
    split = _split_observers(master)
    if split is None:
        return None
    steps: list[tuple[Any, list | None]] = []
    channel: ChannelKernel | None = None
    for block in master.blocks:
        kernels: list | None = None
        if isinstance(block, Channel):
            made = None if channel is not None else channel_kernel(block, master.slots)
            if made is not None:
                channel, kernels = made, [made]
        else:
            kernels = kernel_of(block, Slots(master.slots, block))
        steps.append((block, kernels))
    in_python = sum(kernels is None for _, kernels in steps)
    if in_python * 2 > len(steps):  # mostly Python: the plain loop costs less
        return None
    from cosim_formation.loop import library
    from cosim_formation.loop.runner import CompiledLoop

    lib = library.load(None if channel is None else core_source(channel))
    if lib is None:
        return None
    return CompiledLoop(lib, master, steps, channel, *split)
