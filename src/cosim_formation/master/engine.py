"""The execution policy applied to a run: which loop steps it, each block's path, why.

:func:`choose` is called by :meth:`Master.run <cosim_formation.master.simulation.Master.run>`
once the blocks and observers are started. With the policy's engine ``"compiled"`` it asks
every block for its C forms (:meth:`~cosim_formation.master.block.Block.kernels`), splits
the observers into the checks done in C and those called from Python, and builds the
compiled loop (:func:`cosim_formation.loop.compile_loop`); it returns None, and the plain
loop runs, when

- the engine is ``"plain"`` (asked for: no message);
- the algorithm is Gauss-Seidel, a port of another type than float64 is recorded, or an
  observer in Python runs at every step;
- more than half of the blocks have no C form (called from Python one by one, the plain
  loop costs less);
- the library cannot be built (no compiler, a compiler error).

Each of these but the first is a fallback, said once on stderr
(:func:`cosim_formation.policy.fallback`), and so is a compiled run with blocks called
from Python. :class:`Provenance` records what ran, block by block, for ``summary.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim_formation import policy
from cosim_formation.errors import CompileError
from cosim_formation.loop import CompiledLoop, compile_loop
from cosim_formation.loop.kernels import CoreKernel, FmuKernel, Kernel, LinearKernel, Slots
from cosim_formation.master.observers import FiniteCheck, Observer

#: how many block names a message lists
NAMES = 5


@dataclass
class Provenance:
    """Which path computed a run, and why (the ``provenance`` of summary.json).

    Attributes
    ----------
    asked : str
        The policy's engine.
    engine : str
        The loop that ran: ``"compiled"`` or ``"plain"``.
    reason : str or None
        Why the engine that ran is not the one asked for (None: it is).
    blocks : dict of str to dict
        Per block: ``path`` (``"compiled"``, ``"python"``: called from Python in the
        compiled loop, ``"plain"``), ``form`` (its C form, when compiled) and the block's
        own :meth:`~cosim_formation.master.block.Block.details` (e.g. ``seed``).
    observers : dict of str to dict
        Per observer (its class name): ``path`` as for a block, ``form`` when compiled.

    """

    asked: str
    engine: str = "plain"
    reason: str | None = None
    blocks: dict[str, dict[str, Any]] = field(default_factory=dict)
    observers: dict[str, dict[str, Any]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """The JSON form, versioned (:data:`cosim_formation.policy.PROVENANCE_VERSION`)."""
        return {"version": policy.PROVENANCE_VERSION,
                "engine": {"asked": self.asked, "ran": self.engine, "reason": self.reason},
                "blocks": {name: dict(entry) for name, entry in self.blocks.items()},
                "observers": {name: dict(entry) for name, entry in self.observers.items()}}


def _names(blocks: list[Any]) -> str:
    names = [b.name for b in blocks]
    more = f" and {len(names) - NAMES} more" if len(names) > NAMES else ""
    return ", ".join(names[:NAMES]) + more


def _form(kernels: list[Kernel]) -> str:
    parts = []
    for k in kernels:
        if isinstance(k, CoreKernel):
            parts.append(f"core {k.spec.identifier} ({k.spec.core.name})")
        elif isinstance(k, LinearKernel):
            parts.append("linear map")
        elif isinstance(k, FmuKernel):
            parts.append(f"FMI {k.version}.0 functions")
    return ", ".join(dict.fromkeys(parts))


def split_observers(master: Any) -> tuple[np.ndarray | None, list[Observer],
                                         list[tuple[Observer, CoreKernel]],
                                         dict[str, dict[str, Any]]] | None:
    """(bounds of checks in C, observers in Python, observers in C, provenance entries).

    The entries are each observer's ``provenance.observers`` entry, by its class name.
    None when an observer in Python runs at every step, or the master's order is not the
    compiled loop's (checks, then observers in C, then observers in Python).
    """
    bounds: np.ndarray | None = None
    python: list[Observer] = []
    cores: list[tuple[Observer, CoreKernel]] = []
    entries: dict[str, dict[str, Any]] = {}
    for observer in master.observers:
        name = type(observer).__name__
        if observer is master.recorder:
            entries[name] = {"path": "compiled", "form": "rows copied in C"}
            continue
        if not observer.period:
            entries[name] = {"path": "python"}
            continue
        kernel = observer.kernel(master)
        if kernel is not None:
            if python:
                return None
            cores.append((observer, kernel))
            entries[name] = {"path": "compiled", "form": _form([kernel])}
            continue
        if isinstance(observer, FiniteCheck) and type(observer).step is FiniteCheck.step:
            if python or cores:
                return None
            if bounds is None:
                bounds = np.full(master.buffer.shape, np.inf)
            bounds = np.minimum(bounds, observer.bounds)
            entries[name] = {"path": "compiled", "form": "bounds checked in C"}
        elif observer.period == 1:
            return None
        else:
            python.append(observer)
            entries[name] = {"path": "python"}
    return bounds, python, cores, entries


def kernels_of(block: Any, master: Any) -> list[Kernel] | None:
    """A started block's C forms (None: it is called from Python)."""
    if not all(p.float64 for p in (*block.inputs.values(), *block.outputs.values())):
        return None  # kernels work on the float64 buffer only
    made = block.kernels(Slots(master.slots, block.name), step=master.step)
    return None if made is None else list(made)


def _plain(master: Any, provenance: Provenance, reason: str | None
           ) -> tuple[None, Provenance]:
    provenance.engine, provenance.reason = "plain", reason
    for block in master.blocks:
        provenance.blocks[block.name] = {"path": "plain", **block.details()}
    for observer in master.observers:
        provenance.observers[type(observer).__name__] = {"path": "plain"}
    if reason is not None:
        policy.fallback(f"the plain loop runs: {reason}")
    return None, provenance


def choose(master: Any) -> tuple[CompiledLoop | None, Provenance]:
    """The compiled loop of a started master, or None, and the run's provenance."""
    provenance = Provenance(asked=master.policy.engine)
    if master.policy.engine == "plain":
        return _plain(master, provenance, None)
    if master.algorithm != "jacobi":
        return _plain(master, provenance, f"the compiled loop steps Jacobi only, this run is "
                                          f"{master.algorithm}")
    if master.recorder.records_typed:
        return _plain(master, provenance, "a recorded port is not float64")
    split = split_observers(master)
    if split is None:
        return _plain(master, provenance, "an observer in Python runs at every step")
    steps = [(block, kernels_of(block, master)) for block in master.blocks]
    python = [block for block, kernels in steps if kernels is None]
    if 2 * len(python) > len(steps):
        return _plain(master, provenance, f"{len(python)} of {len(steps)} blocks have no C "
                                          f"form ({_names(python)})")
    try:
        loop = compile_loop(master, steps, bounds=split[0], python=split[1],
                            watchers=split[2])
    except CompileError as exc:
        return _plain(master, provenance, f"the compiled loop cannot be built here: {exc}")
    provenance.engine = "compiled"
    for block, kernels in steps:
        entry: dict[str, Any] = {"path": "python"} if kernels is None else \
            {"path": "compiled", "form": _form(kernels)}
        provenance.blocks[block.name] = {**entry, **block.details()}
    provenance.observers = split[3]
    if python:
        policy.fallback(f"blocks without a C form are called from Python in the compiled "
                        f"loop: {_names(python)}")
    return loop, provenance
