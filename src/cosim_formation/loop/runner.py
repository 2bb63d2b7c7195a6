"""Runs a diagram's steps in the compiled loop, returning to Python only when needed.

:class:`CompiledLoop` is built from a started master (blocks initialised, observers
started). Its :meth:`~CompiledLoop.run` calls ``cl_run`` for chunks of :data:`CHUNK`
steps, refilling the time table (the sources' values for those steps) between chunks, and
handles what the C loop hands back:

- an observer kept in Python due at step k (wall-time budget, progress bar): called with
  (k, t) as the master calls it, between the check and the recorder;
- the check flagged a signal (not finite, or out of the envelope) at step k: every
  observer due at k is called in Python in the master's order (the check raises its own
  message, the rows recorded so far are kept);
- the recorder's chunk is full: a new one is taken;
- an FMU call failed: the block's own error (the stepping helper's ``Group._raise``:
  the same message, status, time, and ``EndRun`` when the FMU asked to end the run).

:attr:`CompiledLoop.reached`, :attr:`~CompiledLoop.culprit` and
:attr:`~CompiledLoop.phase` tell the master where it stopped, for its error message.
"""

from __future__ import annotations

import ctypes
import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from cosim_formation.errors import SimulationError
from cosim_formation.fmu.stepper import Group
from cosim_formation.loop import library as lib_c
from cosim_formation.loop.channel import ChannelCore, ChannelKernel
from cosim_formation.loop.kernels import (
    Column,
    FmuKernel,
    LinearKernel,
    MixerKernel,
    Row,
    SourceKernel,
)
from cosim_formation.master.block import Block
from cosim_formation.master.observers import Observer

#: most steps per call of the C loop (the time table holds this many rows) ...
CHUNK = 16384
#: ... and at most this many numbers in the time table (16 MB)
TABLE_SIZE = 1 << 21
OP_FMU, OP_SOURCE, OP_LINEAR, OP_MIXER, OP_CHANNEL, OP_PYTHON = 1, 2, 3, 4, 5, 6
DONE, CHUNK_END, PAUSE, FLAG, ROWS, FMU, CHANNEL, PYTHON = range(8)
STAGE_OUTPUT, STAGE_UPDATE = 0, 4
_CF_TERMINATE = 4


def _ints(values: Sequence[int]) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(list(values) or [0], dtype=np.intc))


def _ptr(array: np.ndarray) -> int:
    return int(array.ctypes.data)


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
        The loop's library.
    master : Master
        The started master (buffer, step, observers, recorder).
    steps : list of (Block, list of kernels or None)
        Every block in the master's order with its kernels (None: called from Python).
    channel : ChannelKernel or None
        The diagram's channel.
    checks : list of Observer
        The finite checks (and envelopes) the loop does in C.
    python : list of Observer
        The observers called from Python at their period.

    """

    def __init__(self, lib: ctypes.CDLL, master: Any, steps: list[tuple[Any, list | None]],
                 channel: ChannelKernel | None, checks: list[Observer],
                 python: list[Observer]) -> None:
        self.lib, self.master = lib, master
        self.reached: tuple[int, float] = (0, 0.0)
        self.culprit: Any = None
        self.phase = "output"
        self._keep: list[Any] = []
        self._one = np.ones(1)  # the second factor of a term that is not a product
        self._columns: list[Column] = []
        self.python = python
        self.observers = list(master.observers)
        self.recorder = master.recorder
        self._core: ChannelCore | None = None
        c = self.ctx = lib_c.Context()
        buf = master.buffer
        c.buf, c.h, c.n_buf = _ptr(buf), master.step, buf.size
        outs, upds = self._ops(steps, channel)
        c.n_out, c.out = len(outs), self._array(lib_c.Op, outs)
        c.n_upd, c.upd = len(upds), self._array(lib_c.Op, upds)
        self._bounds(checks)
        self._observers(python)
        self.channel = channel

    # --- set-up -----------------------------------------------------------------------
    def _array(self, ctype: Any, items: list) -> int:
        array = (ctype * max(1, len(items)))(*items)
        self._keep.append(array)
        return ctypes.addressof(array)

    def _keep_ints(self, values: Sequence[int]) -> Any:
        array = _ints(values)
        self._keep.append(array)
        return _ptr(array)

    def _keep_doubles(self, values: Sequence[float]) -> Any:
        array = np.ascontiguousarray(np.asarray(list(values) or [0.0], dtype=float))
        self._keep.append(array)
        return _ptr(array)

    def _column(self, column: Column | None) -> int:
        if column is None:
            return -1
        self._columns.append(column)
        return len(self._columns) - 1

    def _rows(self, rows: list[Row], state: np.ndarray | None
              ) -> tuple[Any, int, int | None, Any]:
        """CSR of the terms: starts, addresses of operands and second factors, coefficients.

        The second factors' addresses are None when no term is a product.
        """
        start = [0]
        for row in rows:
            start.append(start[-1] + len(row))
        terms = [t for row in rows for t in row]
        if state is None and any(o < 0 for t in terms for o in t[1:]):
            raise SimulationError("compiled loop: a kernel reads a state it does not have")
        if state is not None and (state.dtype != np.float64 or not state.flags.c_contiguous):
            raise SimulationError("compiled loop: a state is not contiguous float64")
        buf = self.master.buffer.ctypes.data
        at = 0 if state is None else state.ctypes.data

        def address(o: int) -> int:
            return buf + 8 * o if o >= 0 else at + 8 * (-1 - o)

        first = np.asarray([address(t[1]) for t in terms] or [0], dtype=np.uintp)
        self._keep.append(first)
        second = None
        if any(len(t) > 2 for t in terms):
            second_array = np.asarray([address(t[2]) if len(t) > 2 else self._one.ctypes.data
                                       for t in terms], dtype=np.uintp)
            self._keep.append(second_array)
            second = second_array.ctypes.data
        return (self._keep_ints(start), first.ctypes.data, second,
                self._keep_doubles([t[0] for t in terms]))

    def _linear(self, k: LinearKernel) -> lib_c.Linear:
        item = lib_c.Linear()
        item.n_y, item.y_dst = len(k.y_dst), self._keep_ints(k.y_dst)
        item.y_start, item.y_src, item.y_src2, item.y_coef = self._rows(k.y_rows, k.state)
        columns = k.y_columns or [None] * len(k.y_dst)
        item.y_column = self._keep_ints([self._column(c) for c in columns])
        n_x = 0 if k.state is None else k.state.size
        item.n_x = n_x
        if k.state is not None:
            item.x = _ptr(k.state)
            scratch = np.zeros(n_x)
            self._keep.append(scratch)
            item.x_next = _ptr(scratch)
        item.x_start, item.x_src, products, item.x_coef = self._rows(k.x_rows, k.state)
        if products is not None:
            raise SimulationError("compiled loop: a state update with products of signals")
        item.euler = int(k.euler)
        return item

    def _ops(self, steps: list[tuple[Any, list | None]], channel: ChannelKernel | None
             ) -> tuple[list, list]:
        h = self.master.step
        outs: list[lib_c.Op] = []
        upds: list[lib_c.Op] = []
        fmus: list[Any] = []
        linears: list[lib_c.Linear] = []
        mixers: list[lib_c.Mixer] = []
        sources: list[lib_c.Source] = []
        self._py_out: dict[int, tuple[Any, Any]] = {}
        self._py_upd: dict[int, tuple[Any, Any, float]] = {}
        for block, kernels in steps:
            p = block.period
            if kernels is None:  # no kernel: the loop hands the block's calls to Python
                if type(block).output is not Block.output:
                    self._py_out[len(outs)] = (block, block.output)
                    outs.append(lib_c.Op(OP_PYTHON, 0, p, 0.0))
                if block.stateful:
                    self._py_upd[len(upds)] = (block, block.update, p * h)
                    upds.append(lib_c.Op(OP_PYTHON, 0, p, p * h))
                continue
            for k in kernels:
                if isinstance(k, FmuKernel):
                    outs.append(lib_c.Op(OP_FMU, len(fmus), p, 0.0))
                    upds.append(lib_c.Op(OP_FMU, len(fmus), p, p * h))
                    fmus.append(block)
                elif isinstance(k, ChannelKernel):
                    outs.append(lib_c.Op(OP_CHANNEL, 0, p, 0.0))
                    upds.append(lib_c.Op(OP_CHANNEL, 0, p, p * h))
                elif isinstance(k, LinearKernel):
                    outs.append(lib_c.Op(OP_LINEAR, len(linears), p, 0.0))
                    if k.state is not None:
                        upds.append(lib_c.Op(OP_LINEAR, len(linears), p, p * h))
                    linears.append(self._linear(k))
                elif isinstance(k, MixerKernel):
                    outs.append(lib_c.Op(OP_MIXER, len(mixers), p, 0.0))
                    mixers.append(lib_c.Mixer((ctypes.c_int * 4)(*k.u), (ctypes.c_int * 4)(*k.pwm),
                                          k.hover))
                elif isinstance(k, SourceKernel):
                    outs.append(lib_c.Op(OP_SOURCE, len(sources), p, 0.0))
                    sources.append(lib_c.Source(len(k.dst), self._keep_ints(k.dst), self._keep_ints(
                        [self._column(col) for col in k.columns])))
        c = self.ctx
        self.group = Group(self.lib, fmus) if fmus else None
        c.units = ctypes.addressof(self.group._units) if self.group else None
        c.linear = self._array(lib_c.Linear, linears)
        c.mixer = self._array(lib_c.Mixer, mixers)
        c.source = self._array(lib_c.Source, sources)
        self._chunk = max(256, min(CHUNK, TABLE_SIZE // max(1, len(self._columns))))
        self._table = np.zeros((0, 0))
        return outs, upds

    def _bounds(self, checks: list[Observer]) -> None:
        c = self.ctx
        if not checks:
            c.limits = None
            return
        bounds = np.full(self.master.buffer.shape, np.inf)
        for check in checks:
            bounds = np.minimum(bounds, check.bounds)  # type: ignore[attr-defined]
        self._limits = limits(bounds)
        c.limits = _ptr(self._limits)

    def _observers(self, python: list[Observer]) -> None:
        c = self.ctx
        periods = np.asarray([o.period for o in python] or [1], dtype=np.int64)
        self._keep.append(periods)
        c.n_obs, c.obs_period = len(python), _ptr(periods)
        rec = self.recorder
        index = np.ascontiguousarray(rec.index, dtype=np.int64)
        self._keep.append(index)
        c.rec_every = rec.period
        c.rec_n, c.rec_index = index.size, _ptr(index)

    def _start_channel(self, t0: float) -> None:
        c = self.ctx
        kernel = self.channel
        if kernel is None:
            c.channel = None
            return
        self._core = core = ChannelCore(self.lib, kernel, t0)
        # until the run ends the loop holds the channel's state (the block gets it back
        # then): the initial held samples and rings are not kept twice (counters stay)
        state = kernel.block.state
        kernel.block.state = dataclasses.replace(state, held=[], stamp=[], via=[], rings=[],
                                                 samples=[], accept_from=[])
        c.channel = core.handle
        c.ch_n_in, c.ch_in_buf = len(kernel.in_buf), self._keep_ints(kernel.in_buf)
        c.ch_in_vr = self._keep_ints(kernel.in_vr)
        c.ch_n_out, c.ch_out_buf = len(kernel.out_buf), self._keep_ints(kernel.out_buf)
        c.ch_out_vr = self._keep_ints(kernel.out_vr)
        c.ch_counts, c.ch_relayed = _ptr(core.counts), _ptr(core.relayed)
        c.ch_last_k = -1

    # --- run --------------------------------------------------------------------------
    def _fill(self, k: int, t0: float, n: int) -> int:
        """The sources' values for the steps k, k+1, ... (at most to n); the chunk's end."""
        rows = min(self._chunk, n + 1 - k)
        if self._table.shape[1] < rows:  # one column per time function, a row per step
            self._table = np.zeros((max(1, len(self._columns)), rows))
            self.ctx.table = _ptr(self._table)
            self.ctx.table_rows = rows
        steps = np.arange(k, k + rows, dtype=np.int64)
        t = t0 + steps * self.master.step  # t0 + k*h, as the plain loop's times
        for j, column in enumerate(self._columns):
            self._table[j, :rows] = column(t)
        self.ctx.k_table = k
        return k + rows

    def _sync_rows(self) -> None:
        row, free = self.recorder.reserve()
        self.ctx.rec_row = row
        self.ctx.rec_free = free

    def run(self, t0: float, n: int) -> None:
        """Steps 0..n from ``t0`` (s): outputs, observers, rows and updates, as the master.

        Raises what the plain loop raises (EndRun, an FMU's error, an observer's), with
        :attr:`reached`, :attr:`culprit` and :attr:`phase` set.
        """
        c = self.ctx
        c.t0, c.k, c.k_last, c.stage, c.op = t0, 0, n, STAGE_OUTPUT, 0
        h = self.master.step
        try:
            self._start_channel(t0)
            k_end = 0
            while True:
                if c.stage == STAGE_OUTPUT and c.k >= k_end:
                    k_end = self._fill(c.k, t0, n)
                if c.rec_every:
                    self._sync_rows()
                code = self.lib.cl_run(ctypes.byref(c), k_end)
                if c.rec_every:
                    self.recorder.advance(c.rec_written)
                    c.rec_written = 0
                k = int(c.k)
                t = t0 + k * h
                self.reached = (k, t)
                if code == DONE:
                    return
                if code in (CHUNK_END, ROWS):
                    continue
                if code == PAUSE:
                    self._observe(self.python, k, t)
                elif code == FLAG:
                    self._observe(self.observers, k, t)
                    c.stage = STAGE_UPDATE
                elif code == PYTHON:
                    self._python_block(t)
                elif code == FMU:
                    self._fmu_failed(k, t)
                else:
                    self.culprit, self.phase = self.channel.block if self.channel else None, \
                        "update"
                    raise SimulationError("the channel core failed")
        finally:
            if self._core is not None and self.channel is not None:
                # the channel block's state is the core's (snapshots, statistics)
                self.channel.block.state = self._core.state(int(c.ch_last_k))
                self._core.close()
                self._core = None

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

    def _observe(self, observers: list[Observer], k: int, t: float) -> None:
        self.culprit, self.phase = None, "observe"
        for observer in observers:
            if observer.period and k % observer.period == 0:
                observer.step(k, t)
        self.phase = "output"

    def _fmu_failed(self, k: int, t: float) -> None:
        c, group = self.ctx, self.group
        assert group is not None
        i = int(c.failed_unit)
        self.culprit = group.blocks[i]
        self.phase = "output" if c.stage == STAGE_OUTPUT else "update"
        group._failed.value, group._function.value = i, c.failed_function
        code = -1 - c.status if c.failed_function == _CF_TERMINATE else c.status
        group._raise(code, t)
        raise SimulationError(f"block {self.culprit.name!r}: an FMU call failed at t = {t}")
