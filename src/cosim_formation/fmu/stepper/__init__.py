"""One C call per phase for every FMU of a diagram: the stepping helper.

The plain path (:mod:`cosim_formation.fmu.block`) costs each FMU block three ctypes calls
per step (get the outputs; set the inputs; doStep) and the master a Python call each. This
helper, ``stepper.c`` beside this file, does the same FMU calls for a group of FMU blocks in
one C call per phase: ``cf_get`` in the output phase, ``cf_step`` in the update phase.

How it enters a run: :func:`fuse` is the master's hook on its per-residue call lists. For
every residue k % L it takes the due FMU blocks that it can drive (those that publish a
``stepper_spec``: FMI 2.0 / 3.0 Co-Simulation with no direct feedthrough, initialised), and
replaces their calls by one group call placed first in the phase. That gives exactly the
plain path's values: an FMU without feedthrough has outputs that depend on its state only
(so they may be read at any point of the output phase), and in the master's Jacobi update
no update writes a signal (so the order of updates does not matter). FMUs it cannot drive
(direct feedthrough, a block of another kind) keep their plain calls, in place.

Errors are those of the plain path: the failing block's own ``_fail`` builds the message
(block, function, status, time, last successful time), and the group reports that block's
name to the master.

The C source is compiled at first use into the cache folder (:mod:`cosim_formation.native`:
named by the hash of the source and the platform, so a changed source is compiled again).
Without a compiler (or on Windows) the plain path is used. ``COSIM_FORMATION_STEPPER=off``
turns the helper off (the plain path is the tested reference of this one).
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cosim_formation import native
from cosim_formation.errors import FMUError

#: environment variable: "off" turns the helper off
ENV = "COSIM_FORMATION_STEPPER"
SOURCE = Path(__file__).with_name("stepper.c")
#: fewest drivable FMU blocks due at one residue for a group to replace their calls
MIN_GROUP = 2
_CF_SET, _CF_GET, _CF_STEP, _CF_TERMINATE = 1, 2, 3, 4


class _Run(ctypes.Structure):
    _fields_ = [("vr", ctypes.c_void_p), ("n", ctypes.c_size_t), ("values", ctypes.c_void_p),
                ("count", ctypes.c_size_t)]


class _Unit(ctypes.Structure):
    _fields_ = [("version", ctypes.c_int), ("instance", ctypes.c_void_p),
                ("set", ctypes.c_void_p), ("get", ctypes.c_void_p), ("step", ctypes.c_void_p),
                ("inputs", ctypes.POINTER(_Run)), ("n_inputs", ctypes.c_size_t),
                ("outputs", ctypes.POINTER(_Run)), ("n_outputs", ctypes.c_size_t),
                ("last_successful", ctypes.c_double)]


def enabled() -> bool:
    """False when ``COSIM_FORMATION_STEPPER=off`` (or ``0``)."""
    return os.environ.get(ENV, "").strip().lower() not in ("off", "0")


def library() -> ctypes.CDLL | None:
    """The compiled helper (compiled at first use), or None when it cannot be had."""
    lib = native.load(SOURCE)
    if lib is not None and lib.cf_step.argtypes is None:
        lib.cf_get.restype = ctypes.c_int
        lib.cf_step.restype = ctypes.c_int
        lib.cf_step.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_double,
                                ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p]
    return lib


def _address(fn: Any) -> int:
    address = ctypes.cast(fn, ctypes.c_void_p).value
    if address is None:
        raise FMUError("the C stepping helper was given a null FMI function pointer")
    return address


def _runs(items: Sequence[tuple]) -> ctypes.Array:
    runs = (_Run * max(1, len(items)))()
    for run, (vrs, n, ptr, count) in zip(runs, items, strict=False):
        run.vr, run.n, run.values, run.count = ctypes.addressof(vrs), n, ptr, count
    return runs


class Group:
    """Several FMU blocks stepped by one C call per phase (see the module docstring).

    Parameters
    ----------
    lib : ctypes.CDLL
        The compiled helper.
    blocks : sequence of FMUBlock
        Initialised blocks with a ``stepper_spec``.

    """

    def __init__(self, lib: ctypes.CDLL, blocks: Sequence[Any]) -> None:
        self.blocks = list(blocks)
        self._failing = self.blocks[0]
        n = len(self.blocks)
        units = (_Unit * n)()
        keep = []
        for unit, block in zip(units, self.blocks, strict=True):
            spec = block.stepper_spec
            ins, outs = _runs(spec["inputs"]), _runs(spec["outputs"])
            keep += [ins, outs]
            unit.version = spec["version"]
            unit.instance = spec["call"].args[0].value
            unit.set, unit.get, unit.step = (_address(f) for f in spec["functions"])
            unit.inputs, unit.n_inputs = ctypes.cast(ins, ctypes.POINTER(_Run)), \
                len(spec["inputs"])
            unit.outputs, unit.n_outputs = ctypes.cast(outs, ctypes.POINTER(_Run)), \
                len(spec["outputs"])
        self._units, self._keep = units, keep
        failed, function = ctypes.c_size_t(), ctypes.c_int()
        self._failed, self._function = failed, function
        get_args = (units, ctypes.c_size_t(n), ctypes.byref(failed), ctypes.byref(function))
        cf_get, cf_step = lib.cf_get, lib.cf_step
        where = (units, n)
        raise_for = self._raise

        def output(t: float) -> None:
            s = cf_get(*get_args)
            if s:
                raise_for(s, t)

        def update(t: float, h: float) -> None:
            s = cf_step(*where, t, h, failed_ref, function_ref)
            if s:
                raise_for(s, t)

        failed_ref, function_ref = ctypes.byref(failed), ctypes.byref(function)
        self.output = output
        self.update = update

    @property
    def name(self) -> str:
        """The name of the block that failed last (the first block before any failure)."""
        return self._failing.name

    def _raise(self, code: int, t: float) -> None:
        i = self._failed.value
        block = self.blocks[i]
        self._failing = block
        function = self._function.value
        status = code if code > 0 else -1 - code  # -1 - status: the FMU asked to terminate
        spec = block.stepper_spec
        if function in (_CF_SET, _CF_GET):
            block._fail(spec["names"][0 if function == _CF_SET else 1], status, t)
        call, slave = spec["call"], spec["slave"]
        if spec["version"] == 3:  # what the plain call would have left in its flags
            slave._last_time.value = self._units[i].last_successful
            call.terminate.value = function == _CF_TERMINATE
        slave.step_failed(call, status, t)


def _drivable(block: Any) -> bool:
    return getattr(block, "stepper_spec", None) is not None


def fuse(outs: list[list], upds: list[list], out_owner: list[list], upd_owner: list[list]
         ) -> tuple[list[list], list[list], list[list], list[list]]:
    """Replace the due FMU blocks' calls of each residue by group calls (the master's hook).

    Parameters
    ----------
    outs, upds : list of list
        Per residue: the output calls ``f(t)``; the update calls ``(f(t, h), h)``.
    out_owner, upd_owner : list of list
        Per residue: the block of each call, in the same order.

    Returns
    -------
    tuple of four lists
        The same lists with the group calls first in each phase (unchanged when the helper
        is off, cannot be compiled, or fewer than :data:`MIN_GROUP` blocks are drivable).

    """
    if not enabled():
        return outs, upds, out_owner, upd_owner
    if sum(map(_drivable, {id(b): b for row in out_owner for b in row}.values())) < MIN_GROUP:
        return outs, upds, out_owner, upd_owner
    lib = library()
    if lib is None:
        return outs, upds, out_owner, upd_owner
    groups: dict[tuple[int, ...], Group] = {}

    def group(blocks: list[Any]) -> Group:
        key = tuple(id(b) for b in blocks)
        if key not in groups:
            groups[key] = Group(lib, blocks)
        return groups[key]

    new: tuple[list[Any], list[Any], list[Any], list[Any]] = ([], [], [], [])
    for calls, owners, ucalls, uowners in zip(outs, out_owner, upds, upd_owner, strict=True):
        due = [b for b in owners if _drivable(b)]
        if len(due) < MIN_GROUP:
            new[0].append(calls)
            new[2].append(owners)
        else:
            g = group(due)
            keep = [(c, b) for c, b in zip(calls, owners, strict=True) if not _drivable(b)]
            new[0].append([g.output, *(c for c, _ in keep)])
            new[2].append([g, *(b for _, b in keep)])
        by_step: dict[float, list[Any]] = {}
        for (_, hh), b in zip(ucalls, uowners, strict=True):
            if _drivable(b):
                by_step.setdefault(hh, []).append(b)
        fused = [(hh, bs) for hh, bs in by_step.items() if len(bs) >= MIN_GROUP]
        taken = {id(b) for _, bs in fused for b in bs}
        rest = [(c, b) for c, b in zip(ucalls, uowners, strict=True) if id(b) not in taken]
        groups_here = [group(bs) for _, bs in fused]
        new[1].append([*((g.update, hh) for g, (hh, _) in zip(groups_here, fused, strict=True)),
                       *(c for c, _ in rest)])
        new[3].append([*groups_here, *(b for _, b in rest)])
    return new[0], new[1], new[2], new[3]
