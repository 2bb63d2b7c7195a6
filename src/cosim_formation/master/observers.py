"""Observers: what watches a run without being part of the diagram.

An observer has no ports and never writes a signal. The master calls

- ``start(master, t0, steps)`` once before the first step (after the blocks started),
- ``step(k, t)`` after the output phase of every step k with ``k % period == 0`` (the
  signal buffer then holds every output at t_k = t0 + k*h),
- ``stop(k, t, error)`` once at the end, also after a failure (``error`` is then the
  exception, else None), before the blocks are terminated.

An observer stops a run by raising from ``step``: the master then fails the run like a
block failure (:class:`~cosim_formation.master.simulation.BlockFailedError`, with the
rows recorded so far). An observer that only reads signals and keeps a result (the flight
metrics) may offer its ``step`` as a block core for the compiled loop
(:meth:`Observer.kernel`); its ``step`` stays the plain loop's reference. The
:class:`~cosim_formation.master.recorder.Recorder`, the :class:`FiniteCheck`, a progress
bar and the scenario's flight envelope are observers.
"""

from __future__ import annotations

import math
import time
from typing import Any, Protocol

import numpy as np

from cosim_formation.errors import SimulationError
from cosim_formation.loop.kernels import CoreKernel


class Master(Protocol):
    """What an observer reads of the :class:`~cosim_formation.master.simulation.Master`.

    Attributes
    ----------
    buffer : ndarray, shape (n,)
        The signal buffer (every output port's slot).
    slots : mapping of str to (int, tuple of int)
        ``"block.port"`` -> (offset in the buffer, shape).

    """

    buffer: np.ndarray
    slots: dict[str, tuple[int, tuple[int, ...]]]


#: weight of a signal with no bound in the weighted sum of squares (relative to the others)
UNBOUNDED_WEIGHT = 1e-100


class Observer:
    """Base class of observers; every hook does nothing.

    Attributes
    ----------
    period : int
        ``step`` is called at the steps k with ``k % period == 0``; 0: never.

    """

    period: int = 1

    def start(self, master: Master, t0: float, steps: int) -> None:
        """Called once before step 0; ``steps`` is the number of steps to fly."""

    def step(self, k: int, t: float) -> None:
        """Called after the output phase of step ``k`` (time ``t``, s)."""

    def stop(self, k: int, t: float, error: BaseException | None) -> None:
        """Called once at the end; ``k``, ``t`` are the last step reached."""

    def kernel(self, master: Master) -> CoreKernel | None:
        """:meth:`step` as a block core for the compiled loop, or None (called in Python).

        Called after :meth:`start`. The core's ``block_advance(t, h)`` does what ``step``
        does at t, reading its inputs (buffer entries); it raises nothing (an observer in
        C cannot stop a run), and its ``finish`` hook hands the result back.
        """
        return None


class OutOfBoundsError(SimulationError):
    """An observer found a signal outside its bounds (or not finite)."""


#: largest buffer whose check is one dot product (OpenBLAS threads above 10,000 elements)
FINITE_DOT_MAX = 8192


class FiniteCheck(Observer):
    """Stops the run at the first step where a signal is NaN or infinite.

    The test is one BLAS dot product per step. Without bounds it is ``sum(x_i**2)``: finite
    exactly when every signal is finite, unless a finite signal above ~1e154 overflows it.
    A subclass bounds ``|x_i|`` by :meth:`weights`; the test is then
    ``sum((w_i x_i)**2) < s**2`` with ``w_i = s / bound_i`` (``s`` = min(1, smallest bound),
    so that no product overflows) and a tiny positive ``w_i`` for an unbounded signal (inf
    times it stays inf): below the limit, every signal is finite and within its bound. Only
    otherwise are the signals tested one by one. BLAS sets no numpy error state: no
    RuntimeWarning for NaN, inf or overflow.

    Parameters
    ----------
    fast : bool
        Step with the dot-product closures (default); False keeps the plain element-wise
        :meth:`step`, their tested reference.

    """

    period = 1

    def __init__(self, *, fast: bool = True) -> None:
        self.fast = fast
        self._buffer = np.empty(0)
        self._scaled = np.empty(0)
        self._weights = np.empty(0)
        self._bounds = np.empty(0)
        self._slots: dict[str, tuple[int, tuple[int, ...]]] = {}

    def weights(self, master: Master) -> np.ndarray:
        """Per buffer entry the bound on ``|x|``, shape (n,); inf: only finiteness."""
        return np.full(master.buffer.shape, np.inf)

    @property
    def bounds(self) -> np.ndarray:
        """The bound of each buffer entry since :meth:`start`, shape (n,); inf: finite."""
        return self._bounds

    def start(self, master: Master, t0: float, steps: int) -> None:
        """Bind to the master's buffer and precompute the weights."""
        self._buffer = master.buffer
        self._slots = master.slots
        self._bounds = np.asarray(self.weights(master), dtype=float)
        bounded = np.isfinite(self._bounds)
        # weights <= 1 (no overflow in the product), > 0 (inf * w stays inf, no warning):
        # w_i = s / bound_i, and 1e-100 * s for an unbounded signal (|x| < 1e100 adds < s^2)
        scale = min(1.0, float(np.min(self._bounds[bounded]))) if bounded.any() else 1.0
        self._weights = np.where(bounded, scale / np.where(bounded, self._bounds, 1.0),
                                 scale * UNBOUNDED_WEIGHT)
        self._limit = scale * scale
        self._scaled = np.empty_like(self._buffer)
        self._bounded = bool(bounded.any())
        if self.fast:
            self.step = self._fast_step()  # type: ignore[method-assign]

    def step(self, k: int, t: float) -> None:
        """Raise :class:`OutOfBoundsError` when a signal is not finite or out of bounds.

        :meth:`start` replaces this method by one of two closures over the buffer (the
        per-step cost is one or two C calls); this plain method is their reference.
        """
        with np.errstate(invalid="ignore", over="ignore"):
            # |inf| <= inf holds: finiteness is tested on its own for unbounded signals
            if np.all(np.isfinite(self._buffer)) and np.all(np.abs(self._buffer) <= self._bounds):
                return
        self._inspect(t)

    def _fast_step(self) -> Any:
        buffer, inspect, isfinite = self._buffer, self._inspect, math.isfinite
        if buffer.size > FINITE_DOT_MAX:
            # OpenBLAS splits a dot product of more than 10,000 elements over threads,
            # which cost tens of ms per step on a busy machine (a V of 300 followers spent
            # 107 of its 120 s there): the element-wise test takes microseconds
            ok, bounds, bounded_too = np.empty(buffer.shape, dtype=bool), self._bounds, \
                self._bounded

            def elementwise(k: int, t: float) -> None:
                np.isfinite(buffer, out=ok)
                if not ok.all() or (bounded_too and not np.all(np.abs(buffer) <= bounds)):
                    inspect(t)
            return elementwise
        ddot = np.vdot  # BLAS ddot without numpy's error state, and no scipy import
        if not self._bounded:
            def finite(k: int, t: float) -> None:
                if not isfinite(ddot(buffer, buffer)):
                    inspect(t)
            return finite
        weights, scaled, multiply, limit = self._weights, self._scaled, np.multiply, self._limit

        def bounded(k: int, t: float) -> None:
            multiply(buffer, weights, out=scaled)
            if not ddot(scaled, scaled) < limit:  # also for NaN
                inspect(t)
        return bounded

    def _inspect(self, t: float) -> None:
        buffer = self._buffer
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~np.isfinite(buffer)
            if not bad.any():
                bad = np.abs(buffer) > self._bounds
        if not bad.any():
            return
        first = int(np.flatnonzero(bad)[0])
        raise OutOfBoundsError(self.describe(first, float(buffer[first]), t))

    def describe(self, index: int, value: float, t: float) -> str:
        """The message for buffer entry ``index`` holding ``value`` at time ``t``."""
        name = self.signal_name(index)
        if not math.isfinite(value):
            return f"signal {name} is not finite ({value!r})"
        return f"signal {name} = {value:.6g} is outside ±{self._bounds[index]:.6g}"

    def signal_name(self, index: int) -> str:
        """``block.port`` (with ``[i]`` for an element of a vector) of a buffer entry."""
        for name, (offset, shape) in self._slots.items():
            size = int(np.prod(shape, dtype=int))
            if offset <= index < offset + size:
                return name if not shape else f"{name}[{index - offset}]"
        return f"buffer[{index}]"


class WallTimeBudget(Observer):
    """Stops the run when it has taken more than ``seconds`` of wall time.

    Parameters
    ----------
    seconds : float
        The budget, s (> 0).
    period : int
        Steps between two looks at the clock.

    """

    def __init__(self, seconds: float, *, period: int = 100) -> None:
        self.seconds = float(seconds)
        self.period = max(1, int(period))
        self._start = 0.0

    def start(self, master: Master, t0: float, steps: int) -> None:
        """Start the clock."""
        self._start = time.perf_counter()

    def step(self, k: int, t: float) -> None:
        """Raise :class:`OutOfBoundsError` once the budget is spent."""
        spent = time.perf_counter() - self._start
        if spent > self.seconds:
            raise OutOfBoundsError(
                f"the wall-time budget of {self.seconds:g} s is spent ({spent:.3g} s) "
                f"at t = {t:.10g} s")


class ProgressBar(Observer):
    """Moves a tqdm-like bar (``update(n)``, ``close()``) every ``period`` steps.

    Parameters
    ----------
    bar : object
        Has ``update(n)`` and ``close()``.
    period : int
        Steps between two updates.

    """

    def __init__(self, bar: Any, *, period: int) -> None:
        self.bar = bar
        self.period = max(1, int(period))
        self.done = 0

    def start(self, master: Master, t0: float, steps: int) -> None:
        """Start at zero."""
        self.done = 0

    def step(self, k: int, t: float) -> None:
        """Move the bar to step ``k``."""
        self.bar.update(k - self.done)
        self.done = k

    def stop(self, k: int, t: float, error: BaseException | None) -> None:
        """Close the bar."""
        self.bar.close()
