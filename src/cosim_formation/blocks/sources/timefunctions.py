"""Scalar functions of time: steps, pulses, ramps, sines, waypoints, and their sums.

Commands and disturbances are sums of these terms, each with an activation time. A term
that switches at a time ``start`` is active at every communication point t with
``t >= start - TIME_EPS``, so a switch placed on a communication point t0 + k*h takes
effect at that point even when k*h rounds slightly below it.

Every term offers ``value_at(t)``, its value at a time (s), and ``rate_at(t)``, its rate
of change just after ``t`` (its right derivative, unit of the signal per second): what a
receiver of the command needs to integrate it forward (delay compensation).
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim_formation.errors import BlockParameterError

#: Tolerance (s) of the comparison of a communication point with a switching time.
TIME_EPS = 1e-9


def active(t: float, start: float) -> bool:
    """Tell whether a switch at ``start`` (s) has happened at time ``t`` (s)."""
    return t >= start - TIME_EPS


@dataclass(frozen=True)
class Step:
    """``value`` from ``start`` on; a pulse when ``duration`` is given.

    Parameters
    ----------
    value : float
        Height of the step, in the unit of the signal.
    start : float
        Activation time, s.
    duration : float or None
        Length of the pulse, s (the value is back to zero from ``start + duration``).

    """

    value: float
    start: float = 0.0
    duration: float | None = None

    def value_at(self, t: float) -> float:
        """Value at time ``t`` (s)."""
        if not active(t, self.start):
            return 0.0
        if self.duration is not None and active(t, self.start + self.duration):
            return 0.0
        return self.value

    def rate_at(self, t: float) -> float:
        """Rate just after ``t`` (s): zero (a step is constant between its switches)."""
        return 0.0


@dataclass(frozen=True)
class Ramp:
    """``slope * (t - start)`` from ``start`` on, held from ``stop`` on.

    Parameters
    ----------
    slope : float
        Rate, unit of the signal per second.
    start : float
        Activation time, s.
    stop : float or None
        Time from which the ramp holds its value, s; never when None.

    """

    slope: float
    start: float = 0.0
    stop: float | None = None

    def value_at(self, t: float) -> float:
        """Value at time ``t`` (s)."""
        if not active(t, self.start):
            return 0.0
        end = t if self.stop is None else min(t, self.stop)
        return self.slope * (end - self.start)

    def rate_at(self, t: float) -> float:
        """Rate just after ``t`` (s): ``slope`` while ramping, else zero."""
        if not active(t, self.start) or (self.stop is not None and active(t, self.stop)):
            return 0.0
        return self.slope


@dataclass(frozen=True)
class Sine:
    """``bias + amplitude * sin(omega * (t - start) + phase)`` from ``start`` on.

    Parameters
    ----------
    amplitude : float
        Amplitude, unit of the signal.
    omega : float
        Angular frequency, rad/s.
    phase : float
        Phase at ``start``, rad.
    bias : float
        Offset added while active, unit of the signal.
    start : float
        Activation time, s.

    """

    amplitude: float
    omega: float
    phase: float = 0.0
    bias: float = 0.0
    start: float = 0.0

    def value_at(self, t: float) -> float:
        """Value at time ``t`` (s)."""
        if not active(t, self.start):
            return 0.0
        return self.bias + self.amplitude * math.sin(self.omega * (t - self.start) + self.phase)

    def rate_at(self, t: float) -> float:
        """Rate at ``t`` (s): ``amplitude * omega * cos(omega (t - start) + phase)``."""
        if not active(t, self.start):
            return 0.0
        return self.amplitude * self.omega * math.cos(self.omega * (t - self.start)
                                                      + self.phase)


@dataclass(frozen=True)
class Waypoints:
    """Piecewise-linear through ``(times[i], points[i])``, held before and after.

    Parameters
    ----------
    times : sequence of float
        Strictly increasing times, s, at least one.
    points : sequence of float
        Values at those times, unit of the signal.

    """

    times: tuple[float, ...]
    points: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", tuple(float(v) for v in self.times))
        object.__setattr__(self, "points", tuple(float(v) for v in self.points))
        if not self.times or len(self.times) != len(self.points):
            raise BlockParameterError("waypoints: times and points need the same length >= 1")
        if any(b <= a for a, b in itertools.pairwise(self.times)):
            raise BlockParameterError("waypoints: times must increase strictly")

    def value_at(self, t: float) -> float:
        """Value at time ``t`` (s)."""
        return float(np.interp(t, self.times, self.points))

    def rate_at(self, t: float) -> float:
        """Rate just after ``t`` (s): the slope of the segment that starts at or before it."""
        i = bisect.bisect_right(self.times, t + TIME_EPS) - 1
        if i < 0 or i >= len(self.times) - 1:
            return 0.0
        return (self.points[i + 1] - self.points[i]) / (self.times[i + 1] - self.times[i])


Term = Step | Ramp | Sine | Waypoints


@dataclass(frozen=True)
class TimeFunction:
    """A sum of terms; zero when there is none.

    Parameters
    ----------
    terms : sequence of Step, Ramp, Sine or Waypoints
        The terms, added.

    """

    terms: tuple[Term, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        object.__setattr__(self, "terms", tuple(self.terms))

    def value_at(self, t: float) -> float:
        """Value at time ``t`` (s)."""
        total = 0.0
        for term in self.terms:
            total += term.value_at(t)
        return total

    def rate_at(self, t: float) -> float:
        """Rate just after ``t`` (s): the sum of the terms' rates."""
        total = 0.0
        for term in self.terms:
            total += term.rate_at(t)
        return total

    def switch_times(self) -> tuple[float, ...]:
        """Times at which a term switches on or off, s, sorted."""
        times: set[float] = set()
        for term in self.terms:
            if isinstance(term, Waypoints):
                times.update(term.times)
                continue
            times.add(term.start)
            end = getattr(term, "duration", None)
            if end is not None:
                times.add(term.start + end)
            stop = getattr(term, "stop", None)
            if stop is not None:
                times.add(stop)
        return tuple(sorted(times))


def _interval(thresholds: list[float], t: float) -> tuple[float, float]:
    """The times [lo, hi) around ``t`` (s) between two of the sorted ``thresholds``."""
    i = bisect.bisect_right(thresholds, t)
    lo = thresholds[i - 1] if i else -math.inf
    hi = thresholds[i] if i < len(thresholds) else math.inf
    return lo, hi


class HeldFunction:
    """``function.value_at(t)``, the same numbers, with its steps evaluated once per interval.

    The leading :class:`Step` terms of a sum are constant between their switch times: their
    sum is kept and computed again only when ``t`` leaves the interval between two switches
    (``start - TIME_EPS``, the comparison :func:`active` makes). The terms after them (a
    ramp, a sine, waypoints, or a step after those) are evaluated at every call, added in
    the same order as :meth:`TimeFunction.value_at`, so the result is the same float.

    Parameters
    ----------
    function : TimeFunction
        The function.

    """

    def __init__(self, function: TimeFunction) -> None:
        terms = function.terms
        n = next((i for i, term in enumerate(terms) if not isinstance(term, Step)), len(terms))
        self.head = TimeFunction(terms[:n])
        self.tail = terms[n:]
        self.thresholds = sorted({x - TIME_EPS for x in self.head.switch_times()})
        self.constant = not self.tail
        self.lo, self.hi = math.inf, -math.inf  # nothing kept: the first call evaluates
        self.value = 0.0

    def __call__(self, t: float) -> float:
        """Value at time ``t`` (s), equal to ``function.value_at(t)``."""
        if not self.lo <= t < self.hi:
            self.lo, self.hi = _interval(self.thresholds, t)
            self.value = self.head.value_at(t)
        total = self.value
        for term in self.tail:
            total += term.value_at(t)
        return total


class HeldVector:
    """The values of several time functions at ``t`` as one array, kept between switches.

    The entries that are sums of steps are computed again only when ``t`` crosses a
    switch time of any of them; every other entry is its :class:`HeldFunction` at ``t``.

    Parameters
    ----------
    functions : sequence of TimeFunction
        One per entry.

    """

    def __init__(self, functions: Sequence[TimeFunction]) -> None:
        self.functions = [HeldFunction(f) for f in functions]
        self._steps = [(i, f) for i, f in enumerate(self.functions) if f.constant]
        self._varying = [(i, f) for i, f in enumerate(self.functions) if not f.constant]
        self.thresholds = sorted({x for _, f in self._steps for x in f.thresholds})
        self.values = np.zeros(len(self.functions))
        self.lo, self.hi = math.inf, -math.inf  # nothing kept: the first call evaluates

    def __call__(self, t: float) -> np.ndarray:
        """The values at ``t`` (s), shape (n,); the same array object at every call."""
        values = self.values
        if not self.lo <= t < self.hi:  # a sum of steps switches: compute them again
            self.lo, self.hi = _interval(self.thresholds, t)
            for i, f in self._steps:
                values[i] = f(t)
        for i, f in self._varying:
            values[i] = f(t)
        return values


def term_from_table(table: object) -> Term:
    """The term of a command table (``kind`` and its fields, as the scenario schema has).

    Raises
    ------
    BlockParameterError
        A ``kind`` other than step, ramp, sine, waypoints.

    """
    t: Any = table
    if t.kind == "step":
        return Step(t.value, t.start, t.duration)
    if t.kind == "ramp":
        return Ramp(t.slope, t.start, t.stop)
    if t.kind == "sine":
        return Sine(t.amplitude, t.omega, t.phase, t.bias, t.start)
    if t.kind == "waypoints":
        return Waypoints(tuple(t.times), tuple(t.points))
    raise BlockParameterError(f"command term kind {t.kind!r}; allowed step, ramp, sine, "
                              "waypoints")


def function_from_terms(tables: Sequence[object]) -> TimeFunction:
    """The sum of the terms of command tables (one axis of ``[command]``)."""
    return TimeFunction(tuple(term_from_table(t) for t in tables))
