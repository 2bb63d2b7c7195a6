"""Runs a diagram's steps in the compiled loop, returning to Python only when needed.

A :class:`CompiledLoop` is built from a started master (blocks initialised, observers
started) and each block's kernels (:mod:`cosim_formation.loop.kernels`; None: the block is
called from Python in its place). Its :meth:`~CompiledLoop.run` starts the block cores,
calls ``cl_run`` and handles what the C loop hands back:

- an observer kept in Python due at step k (wall-time budget, progress bar): called with
  (k, t) as the master calls it, between the check and the recorder (an observer whose
  step is a block core, a *watcher*, is advanced in C instead, and its ``finish`` hook
  hands its result back when the run ends);
- the check flagged a signal (not finite, or out of the envelope) at step k: every
  observer due at k is called in Python in the master's order (the check raises its own
  message, the rows recorded so far are kept);
- the recorder's chunk is full: a new one is taken;
- a block without a kernel is due: its ``output`` or ``update`` is called;
- an FMU call failed: the block's own error (its kernel's ``fail``: the same message,
  status and time as the plain path, and ``EndRun`` when the FMU asked to end the run;
  an ``EndRun`` of a block that completed its step lets the loop complete the step and
  record the next row before it ends, as the plain loop does);
- a block core failed: a SimulationError with the core's message.

The loop knows nothing of the master's classes: it reads ``buffer``, ``step``,
``observers`` and ``recorder`` of the object it is given. :attr:`CompiledLoop.reached`,
:attr:`~CompiledLoop.culprit` and :attr:`~CompiledLoop.phase` tell the master where it
stopped, for its error message.
"""

from __future__ import annotations

import ctypes
import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np

from cosim_formation.errors import EndRun, SimulationError
from cosim_formation.loop import library as lib_c
from cosim_formation.loop.cores import CoreInstance
from cosim_formation.loop.kernels import CoreKernel, FmuKernel, Kernel, LinearKernel, Row

OP_FMU, OP_LINEAR, OP_CORE, OP_PYTHON = 1, 2, 3, 4
DONE, CHUNK_END, PAUSE, FLAG, ROWS, FMU, CORE, PYTHON = range(8)
STAGE_OUTPUT, STAGE_UPDATE = 0, 4


class _Run(ctypes.Structure):
    _fields_ = [("vr", ctypes.c_void_p), ("n", ctypes.c_size_t), ("values", ctypes.c_void_p),
                ("count", ctypes.c_size_t)]


class _Unit(ctypes.Structure):
    _fields_ = [("version", ctypes.c_int), ("instance", ctypes.c_void_p),
                ("set", ctypes.c_void_p), ("get", ctypes.c_void_p), ("step", ctypes.c_void_p),
                ("inputs", ctypes.POINTER(_Run)), ("n_inputs", ctypes.c_size_t),
                ("outputs", ctypes.POINTER(_Run)), ("n_outputs", ctypes.c_size_t),
                ("last_successful", ctypes.c_double), ("early_return", ctypes.c_int),
                ("feedthrough", ctypes.c_int), ("post", ctypes.c_void_p),
                ("posted", ctypes.c_int)]


def _ptr(array: np.ndarray) -> int:
    return int(array.ctypes.data)


def _address(fn: Any) -> int:
    address = ctypes.cast(fn, ctypes.c_void_p).value
    if address is None:
        raise SimulationError("compiled loop: a null FMI function pointer")
    return address


def limits(bounds: np.ndarray) -> np.ndarray:
    """The check's integer limits of ``bounds`` (``loop.c``, ``check``), int64.

    An entry passes when it is finite and ``|x| <= bound``: the bits of ``|x|`` are at
    most those of ``min(bound, largest finite double)``; a negative or NaN bound lets
    nothing pass (-1), as ``|x| <= bound`` in Python.
    """
    finite = np.abs(np.minimum(bounds, np.finfo(float).max))  # -0.0 as 0.0
    out = np.ascontiguousarray(finite).view(np.int64).copy()
    out[~(bounds >= 0.0)] = -1
    return out


class CompiledLoop:
    """One diagram's compiled loop, ready to run (see the module docstring).

    Parameters
    ----------
    lib : ctypes.CDLL
        The loop's library, with the cores of the kernels.
    prefixes : list of str
        The prefix of each core kernel's core in ``lib``, in the order of the steps.
    master : object
        The started master: ``buffer``, ``step``, ``observers``, ``recorder``.
    steps : list of (Block, list of Kernel or None)
        Every block in the master's order with its kernels (None: called from Python).
    bounds : ndarray or None
        The bound of every buffer entry the loop checks in C (None: no check).
    python : list of Observer
        The observers called from Python at their period.
    watchers : list of (Observer, CoreKernel)
        The observers whose step runs in C; their cores' prefixes follow the steps' in
        ``prefixes``.

    """

    def __init__(self, lib: ctypes.CDLL, prefixes: list[str], master: Any,
                 steps: list[tuple[Any, list[Kernel] | None]], bounds: np.ndarray | None,
                 python: list[Any], watchers: list[tuple[Any, CoreKernel]] | None = None
                 ) -> None:
        self.lib, self.master = lib, master
        self.reached: tuple[int, float] = (0, 0.0)
        self.culprit: Any = None
        self.phase = "output"
        self._keep: list[Any] = []
        self.python = python
        self._watchers = list(watchers or [])
        self.recorder = master.recorder
        self._prefixes = list(prefixes)
        self._cores: list[tuple[Any, CoreKernel]] = []
        self._live: list[tuple[CoreInstance, CoreKernel]] = []
        self._watching: dict[int, tuple[CoreInstance, CoreKernel]] = {}
        c = self.ctx = lib_c.Context()
        buf = master.buffer
        c.buf, c.h, c.n_buf = _ptr(buf), master.step, buf.size
        outs, upds = self._ops(steps)
        c.n_out, c.out = len(outs), self._array(lib_c.Op, outs)
        c.n_upd, c.upd = len(upds), self._array(lib_c.Op, upds)
        self._watch_table = (lib_c.Core * max(1, len(self._watchers)))()
        c.n_watch, c.watch = len(self._watchers), ctypes.addressof(self._watch_table)
        c.watch_period = self._hold([o.period for o, _ in self._watchers], np.int64, 1)
        c.limits = None if bounds is None else self._hold(limits(bounds).tolist(), np.int64)
        c.n_obs, c.obs_period = len(python), self._hold([o.period for o in python], np.int64, 1)
        c.rec_every = self.recorder.period
        c.rec_n = self.recorder.index.size
        c.rec_index = self._hold(self.recorder.index.tolist(), np.int64)

    # --- set-up -----------------------------------------------------------------------
    def _array(self, ctype: Any, items: list) -> int:
        array = (ctype * max(1, len(items)))(*items)
        self._keep.append(array)
        return ctypes.addressof(array)

    def _hold(self, values: Sequence[Any], dtype: Any = np.intc, empty: Any = 0) -> int:
        """The address of ``values`` as a C array of ``dtype`` kept while the loop lives."""
        array = np.ascontiguousarray(np.asarray(list(values) or [empty], dtype=dtype))
        self._keep.append(array)
        return _ptr(array)

    def _rows(self, rows: list[Row], state: np.ndarray | None) -> tuple[Any, int, Any]:
        """CSR of the terms: starts, addresses of the operands, coefficients."""
        start = [0, *itertools.accumulate(len(row) for row in rows)]
        terms = [t for row in rows for t in row]
        if state is None and any(o < 0 for _, o in terms):
            raise SimulationError("compiled loop: a kernel reads a state it does not have")
        if state is not None and (state.dtype != np.float64 or not state.flags.c_contiguous):
            raise SimulationError("compiled loop: a state is not contiguous float64")
        buf = self.master.buffer.ctypes.data
        at = 0 if state is None else state.ctypes.data
        first = [buf + 8 * o if o >= 0 else at + 8 * (-1 - o) for _, o in terms]
        return (self._hold(start), self._hold(first, np.uintp),
                self._hold([coef for coef, _ in terms], float, 0.0))

    def _linear(self, k: LinearKernel) -> lib_c.Linear:
        item = lib_c.Linear()
        item.n_y, item.y_dst = len(k.y_dst), self._hold(k.y_dst)
        item.y_start, item.y_src, item.y_coef = self._rows(k.y_rows, k.state)
        if k.state is not None:  # else n_x stays 0
            item.n_x, item.x = k.state.size, _ptr(k.state)
            item.x_next = self._hold([0.0] * k.state.size, float, 0.0)
        item.x_start, item.x_src, item.x_coef = self._rows(k.x_rows, k.state)
        item.euler = int(k.euler)
        return item

    def _unit(self, k: FmuKernel, unit: _Unit) -> None:
        runs = []
        for items in (k.inputs, k.outputs):
            array = (_Run * max(1, len(items)))()
            for run, (vrs, n, address, count) in zip(array, items, strict=False):
                run.vr, run.n, run.values, run.count = ctypes.addressof(vrs), n, address, count
            runs.append(array)
        self._keep += runs
        unit.version, unit.instance = k.version, k.instance
        unit.set, unit.get, unit.step = (_address(f) for f in k.functions)
        unit.inputs, unit.n_inputs = ctypes.cast(runs[0], ctypes.POINTER(_Run)), len(k.inputs)
        unit.outputs = ctypes.cast(runs[1], ctypes.POINTER(_Run))
        unit.n_outputs = len(k.outputs)
        unit.feedthrough = int(k.feedthrough)
        unit.post = None if k.post is None else _address(k.post)

    def _ops(self, steps: list[tuple[Any, list[Kernel] | None]]) -> tuple[list, list]:
        h = self.master.step
        outs: list[lib_c.Op] = []
        upds: list[lib_c.Op] = []
        self._fmus: list[tuple[Any, FmuKernel]] = []
        linears: list[lib_c.Linear] = []
        self._py_out: dict[int, tuple[Any, Any]] = {}
        self._py_upd: dict[int, tuple[Any, Any, float]] = {}
        for block, kernels in steps:
            p = block.period
            if kernels is None:  # no kernel: the loop hands the block's calls to Python
                if block.emits:
                    self._py_out[len(outs)] = (block, block.output)
                    outs.append(lib_c.Op(OP_PYTHON, 0, p, 0.0))
                if block.stateful:
                    self._py_upd[len(upds)] = (block, block.update, p * h)
                    upds.append(lib_c.Op(OP_PYTHON, 0, p, p * h))
                continue
            for k in kernels:
                if isinstance(k, FmuKernel):
                    outs.append(lib_c.Op(OP_FMU, len(self._fmus), p, 0.0))
                    upds.append(lib_c.Op(OP_FMU, len(self._fmus), p, p * h))
                    self._fmus.append((block, k))
                elif isinstance(k, LinearKernel):
                    outs.append(lib_c.Op(OP_LINEAR, len(linears), p, 0.0))
                    if k.state is not None:
                        upds.append(lib_c.Op(OP_LINEAR, len(linears), p, p * h))
                    linears.append(self._linear(k))
                else:
                    outs.append(lib_c.Op(OP_CORE, len(self._cores), p, 0.0))
                    if k.update:
                        upds.append(lib_c.Op(OP_CORE, len(self._cores), p, p * h))
                    self._cores.append((block, k))
        c = self.ctx
        self._upd_h = [op.h for op in upds]
        self._units = (_Unit * max(1, len(self._fmus)))()
        for unit, (_, k) in zip(self._units, self._fmus, strict=False):
            self._unit(k, unit)
        c.units = ctypes.addressof(self._units) if self._fmus else None
        c.n_post = sum(k.post is not None for _, k in self._fmus)  # 0: no posting pass
        c.linear = self._array(lib_c.Linear, linears)
        self._core_table = (lib_c.Core * max(1, len(self._cores)))()
        c.core = ctypes.addressof(self._core_table)
        return outs, upds

    def _start_cores(self, t0: float) -> None:
        """A new instance of every core, its parameters set, started at ``t0``."""
        cores = [(self._core_table, i, block, k) for i, (block, k) in enumerate(self._cores)]
        cores += [(self._watch_table, i, observer, k)
                  for i, (observer, k) in enumerate(self._watchers)]
        prefixes = iter(self._prefixes)
        for table, i, owner, k in cores:
            self.culprit, self.phase = owner, "initialize"
            core = CoreInstance(self.lib, next(prefixes), k.spec, k.block)
            self._live.append((core, k))
            core.set(k.parameters)
            if k.prepare is not None:
                k.prepare(core)
            core.start(t0)
            self._fill(table[i], core, k)
            if table is self._watch_table:
                self._watching[id(owner)] = (core, k)
        self.culprit, self.phase = None, "output"

    def _fill(self, item: Any, core: CoreInstance, k: CoreKernel) -> None:
        """The ``cl_core`` of a started instance."""
        item.core, item.real = core.pointer, core.real_address
        item.evaluate = core.address("block_evaluate")
        item.advance = core.address("block_advance")
        item.feedthrough = int(k.spec.feedthrough)
        item.n_in, item.in_buf, item.in_vr = len(k.in_buf), self._hold(k.in_buf), \
            self._hold(k.in_vr)
        item.n_out, item.out_buf, item.out_vr = len(k.out_buf), self._hold(k.out_buf), \
            self._hold(k.out_vr)

    def _stop_cores(self) -> None:
        """Each core's ``finish`` hook, then free it (every one, also after an error)."""
        problems = []
        for core, k in self._live:
            try:
                if k.finish is not None and core.started:
                    k.finish(core)
            except Exception as exc:  # free the others first
                problems.append(f"block {k.block!r}: {exc}")
            finally:
                core.free()
        self._live, self._watching = [], {}
        if problems:
            raise SimulationError("; ".join(problems))

    # --- run --------------------------------------------------------------------------
    def run(self, t0: float, n: int) -> None:
        """Steps 0..n from ``t0`` (s): outputs, observers, rows and updates, as the master.

        Raises what the plain loop raises (EndRun, an FMU's error, an observer's), with
        :attr:`reached`, :attr:`culprit` and :attr:`phase` set.
        """
        c = self.ctx
        c.t0, c.k, c.k_last, c.stage, c.op = t0, 0, n, STAGE_OUTPUT, 0
        h = self.master.step
        self._ending: EndRun | None = None
        try:
            self._start_cores(t0)
            while True:
                if c.rec_every:  # room for rows in the recorder's chunk
                    c.rec_row, c.rec_free = self.recorder.reserve()
                code = self.lib.cl_run(ctypes.byref(c), n + 1)
                if c.rec_every:
                    self.recorder.advance(c.rec_written)
                    c.rec_written = 0
                k = int(c.k)
                t = t0 + k * h
                self.reached = (k, t)
                if code == DONE:
                    if self._ending is not None:
                        raise self._ending
                    return
                if code in (CHUNK_END, ROWS):
                    continue
                if code == PAUSE:
                    self._observe_python(k, t)
                elif code == FLAG:  # every observer due at k, in the master's order
                    self._observe_flagged(k, t)
                    c.stage = STAGE_UPDATE
                elif code == PYTHON:
                    self._step_or_end(self._python_block, t)
                elif code == FMU:
                    self._step_or_end(self._fmu_failed, t)
                else:
                    self._core_failed(t)
        finally:
            self._stop_cores()

    def _step_or_end(self, call: Any, t: float) -> None:
        """Make a Python call of the loop (a block's call, an FMU's failure).

        An update that ended the run after completing its step lets the step go on: the
        next op, then one more row (``k_last`` = k + 1), then the loop raises it.
        """
        try:
            call(t)
        except EndRun as end:
            c = self.ctx
            if not end.completed or c.stage != STAGE_UPDATE:
                raise
            self._ending = self._ending or end
            c.k_last = c.k + 1
            c.op += 1

    def _python_block(self, t: float) -> None:
        """Call the due block that has no kernel, then go on with the next op."""
        c = self.ctx
        if c.stage == STAGE_OUTPUT:
            self.culprit, output = self._py_out[c.op]
            self.phase = "output"
            output(t)
        else:
            self.culprit, update, hh = self._py_upd[c.op]
            self.phase = "update"
            update(t, hh)
        c.op += 1

    def _observe_python(self, k: int, t: float) -> None:
        """Every Python observer due at k, in order (none of them has a core)."""
        self.culprit, self.phase = None, "observe"
        for observer in self.python:
            if observer.period and k % observer.period == 0:
                observer.step(k, t)
        self.phase = "output"

    def _observe_flagged(self, k: int, t: float) -> None:
        """Every observer due at k in the master's order, a watcher's core from Python."""
        self.culprit, self.phase = None, "observe"
        buf = self.master.buffer
        for observer in self.master.observers:
            if not observer.period or k % observer.period:
                continue
            watched = self._watching.get(id(observer))
            if watched is None:
                observer.step(k, t)
                continue
            core, kernel = watched
            core.reals[kernel.in_vr] = buf[kernel.in_buf]
            core.advance(t, self.master.step)
        self.phase = "output"

    def _fmu_failed(self, t: float) -> None:
        c = self.ctx
        i = int(c.failed_unit)
        self.culprit, kernel = self._fmus[i]
        self.phase = "output" if c.stage == STAGE_OUTPUT else "update"
        unit = self._units[i]
        h = self._upd_h[c.op] if c.stage == STAGE_UPDATE else 0.0
        kernel.fail(int(c.failed_function), int(c.status), t, h,
                    float(unit.last_successful), bool(unit.early_return))
        raise SimulationError(f"block {self.culprit.name!r}: an FMU call failed at t = {t}")

    def _core_failed(self, t: float) -> None:
        c = self.ctx
        index = int(c.failed_core)
        message = (c.message or b"").decode(errors="replace")
        if index < 0:  # a watcher: an observer, no block
            self.culprit, self.phase = None, "observe"
            observer, _ = self._watchers[-1 - index]
            raise SimulationError(f"observer {type(observer).__name__}: its core failed at "
                                  f"t = {t:.10g} s: {message}")
        self.culprit, _ = self._cores[index]
        self.phase = "output" if c.stage == STAGE_OUTPUT else "update"
        raise SimulationError(f"block {self.culprit.name!r}: its core failed at t = {t:.10g}"
                              f" s: {message}")
