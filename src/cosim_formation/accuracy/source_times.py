"""The source time, in continuous time, of the leader sample a follower holds at t.

In continuous time a link sends at every instant; a stream sent at s over a link of delay D
arrives at s + D, unless the link is down at s or at s + D (down windows ``[start, end)``).
A node holds the newest sample of the origin it has received, and under relaying forwards
it on all its links. The *source time* ``sigma_v(t)`` of node v is the time at which the
sample it holds at t was taken at the origin: ``sigma_origin(t) = t`` and

    sigma_v(t) = max over links u -> v of  sup { sigma_u(tau - D_uv) : tau <= t, tau and
                 tau - D_uv both outside the link's down windows, tau - D_uv >= t0 }

(only links from the origin under relay ``"none"``), or :data:`NONE` before anything has
arrived (the node then holds the origin's initial value). Each ``sigma`` is nondecreasing
and piecewise linear with slopes 1 (samples flow, lag constant) and 0 (a sample is held);
this module builds them exactly as :class:`Piecewise` functions by a fixed-point iteration
(each round makes the result exact over one more shortest delay).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

#: source time of "nothing received yet" (the initial value is held)
NONE = -1.0e30


@dataclass(frozen=True)
class Piecewise:
    """A right-continuous piecewise-linear function on [t0, t_end].

    Segment i covers ``[start[i], start[i+1])`` (the last one up to ``t_end``) and is
    ``left[i] + slope[i] * (t - start[i])``; a jump between segments is allowed.

    Attributes
    ----------
    start, left, slope : numpy.ndarray
        Shape (n,), s, s and 1.
    t_end : float
        End of the domain, s.

    """

    start: np.ndarray
    left: np.ndarray
    slope: np.ndarray
    t_end: float

    @staticmethod
    def constant(t0: float, t_end: float, value: float) -> Piecewise:
        """``value`` on the whole domain."""
        return Piecewise(np.array([t0]), np.array([value]), np.array([0.0]), t_end)

    @staticmethod
    def identity(t0: float, t_end: float) -> Piecewise:
        """``t`` on the whole domain."""
        return Piecewise(np.array([t0]), np.array([t0]), np.array([1.0]), t_end)

    def __call__(self, t: float) -> float:
        """Value at ``t`` (s)."""
        return self.at(t)[0]

    def at(self, t: float, *, side: Literal["left", "right"] = "right") -> tuple[float, float]:
        """Value and slope at ``t`` (s); ``side="left"``: the left limit at a knot."""
        i = max(0, int(np.searchsorted(self.start, t, side=side)) - 1)
        return float(self.left[i] + self.slope[i] * (t - self.start[i])), float(self.slope[i])

    def segments(self) -> list[tuple[float, float, float, float]]:
        """``(start, stop, left value, slope)`` of each segment."""
        stops = [*self.start[1:], self.t_end]
        return list(zip(self.start.tolist(), stops, self.left.tolist(), self.slope.tolist(),
                        strict=True))

    def lag_segments(self) -> list[tuple[float, float, float | None]]:
        """``(start, stop, lag)``: lag t - sigma(t) on a flowing segment, None when held."""
        return [(a, b, (a - v) if s == 1.0 and v > NONE / 2 else None)
                for a, b, v, s in self.segments()]


def _from_pieces(pieces: Sequence[tuple[float, float, float]], t_end: float) -> Piecewise:
    """Merge ``(start, left, slope)`` pieces, dropping empty and repeated ones."""
    start: list[float] = []
    left: list[float] = []
    slope: list[float] = []
    for a, v, s in pieces:
        if start and a <= start[-1] + 1e-12:
            start[-1], left[-1], slope[-1] = a, v, s  # an empty piece before: replaced
            continue
        if start and s == slope[-1] and math.isclose(
                left[-1] + slope[-1] * (a - start[-1]), v, rel_tol=0, abs_tol=1e-12):
            continue  # continues the previous piece
        start.append(a)
        left.append(v)
        slope.append(s)
    return Piecewise(np.array(start), np.array(left), np.array(slope), t_end)


def up_intervals(down: Sequence[tuple[float, float]], delay: float, t0: float,
                 t_end: float) -> list[tuple[float, float]]:
    """Arrival times tau in [t0 + delay, t_end] whose sending and arrival avoid ``down``."""
    blocked = [(a, b) for a, b in down] + [(a + delay, b + delay) for a, b in down]
    blocked.sort()
    result = []
    cursor = t0 + delay
    for a, b in blocked:
        if b <= cursor:
            continue
        if a > cursor:
            result.append((cursor, min(a, t_end)))
        cursor = max(cursor, b)
        if cursor >= t_end:
            break
    if cursor < t_end:
        result.append((cursor, t_end))
    return [(a, b) for a, b in result if b > a]


def through_link(sender: Piecewise, *, delay: float, up: Sequence[tuple[float, float]],
                 t0: float) -> Piecewise:
    """What a link delivers: the newest ``sender(tau - delay)`` with tau up and <= t."""
    t_end = sender.t_end
    pieces: list[tuple[float, float, float]] = [(t0, NONE, 0.0)]
    for i, (a, b) in enumerate(up):
        for s0, s1, v, s in sender.segments():
            lo, hi = max(a, s0 + delay), min(b, s1 + delay)
            if hi > lo:
                pieces.append((lo, v + s * (lo - delay - s0), s))
        nxt = up[i + 1][0] if i + 1 < len(up) else t_end
        if b < nxt:  # held from the end of the window (left limit of the sender there)
            pieces.append((b, sender.at(b - delay, side="left")[0], 0.0))
    return _from_pieces(sorted(pieces, key=lambda p: p[0]), t_end)


def maximum(f: Piecewise, g: Piecewise) -> Piecewise:
    """The pointwise maximum of two functions on the same domain."""
    knots = np.union1d(f.start, g.start)
    pieces: list[tuple[float, float, float]] = []
    for i, a in enumerate(knots):
        b = knots[i + 1] if i + 1 < len(knots) else f.t_end
        (fa, fs), (ga, gs) = f.at(a), g.at(a)
        first = (fa, fs) if (fa, fs) >= (ga, gs) else (ga, gs)
        second = (ga, gs) if first == (fa, fs) else (fa, fs)
        pieces.append((a, first[0], first[1]))
        if second[1] > first[1]:  # the steeper one may overtake within the segment
            cross = a + (first[0] - second[0]) / (second[1] - first[1])
            if a < cross < b:
                pieces.append((cross, second[0] + second[1] * (cross - a), second[1]))
    return _from_pieces(pieces, f.t_end)


@dataclass(frozen=True)
class LinkTimes:
    """One directed link in continuous time: delay (s) and down windows [start, end)."""

    sender: str
    receiver: str
    delay: float
    down: tuple[tuple[float, float], ...] = ()


def source_times(links: Sequence[LinkTimes], *, origin: str, nodes: Sequence[str],
                 t0: float, t_end: float, relay: bool) -> dict[str, Piecewise]:
    """``sigma_v`` of every node for the origin's samples of one stream.

    Parameters
    ----------
    links : sequence of LinkTimes
        The links with this stream's delay.
    origin : str
        The vehicle whose samples travel.
    nodes : sequence of str
        Every vehicle.
    t0, t_end : float
        Domain, s.
    relay : bool
        Nodes forward the samples they hold (False: only links from the origin count).

    Returns
    -------
    dict of str to Piecewise
        Source time of each node (the identity for the origin).

    """
    sigma = {v: Piecewise.constant(t0, t_end, NONE) for v in nodes}
    sigma[origin] = Piecewise.identity(t0, t_end)
    used = [k for k in links if relay or k.sender == origin]
    ups = {id(k): up_intervals(k.down, k.delay, t0, t_end) for k in used}
    positive = [k.delay for k in used if k.delay > 0.0]
    rounds = len(nodes) + 2 + (math.ceil((t_end - t0) / min(positive)) if positive else 0)
    for _ in range(rounds):
        new = dict(sigma)
        for v in nodes:
            if v == origin:
                continue
            best = Piecewise.constant(t0, t_end, NONE)
            for k in used:
                if k.receiver == v:
                    best = maximum(best, through_link(sigma[k.sender], delay=k.delay,
                                                      up=ups[id(k)], t0=t0))
            new[v] = best
        if all(_same(new[v], sigma[v]) for v in nodes):
            return new
        sigma = new
    return sigma


def _same(f: Piecewise, g: Piecewise) -> bool:
    return (f.start.shape == g.start.shape and np.array_equal(f.start, g.start)
            and np.array_equal(f.left, g.left) and np.array_equal(f.slope, g.slope))
