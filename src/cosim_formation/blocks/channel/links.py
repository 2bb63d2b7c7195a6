"""Streams, links, delays in whole steps, and when each link is down.

Nothing here changes while a channel runs: a :class:`Link` is a description, and a
:class:`LinkSchedule` answers "which links are down at t" from the down windows of all
links (the answer is cached per interval between two switches, it never depends on the
run).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from cosim_formation.blocks.sources.timefunctions import TIME_EPS


@dataclass(frozen=True)
class Stream:
    """A signal a vehicle sends: name, shape (n,) and units."""

    name: str
    size: int
    unit: str | tuple[str, ...] | None


@dataclass(frozen=True)
class Link:
    """One directed link.

    Parameters
    ----------
    sender, receiver : str
        Vehicle names.
    delays : mapping of str to float
        Transport delay of each stream, s (a missing stream: one step).
    down : sequence of (float, float)
        Windows [start, end) in s during which the link carries nothing (end may be inf).
    loss : float
        Probability that a transmission is lost, 0 <= loss <= 1.
    period : int
        The sender transmits every ``period`` base steps (1 / (rate * h)).

    """

    sender: str
    receiver: str
    delays: Mapping[str, float] = field(default_factory=dict)
    down: tuple[tuple[float, float], ...] = ()
    loss: float = 0.0
    period: int = 1

    @property
    def label(self) -> str:
        """``"sender->receiver"``."""
        return f"{self.sender}->{self.receiver}"


def delay_steps(delay: float, h: float) -> int:
    """Whole steps of a delay: exact for a whole number of steps, else rounded up; >= 1.

    Parameters
    ----------
    delay : float
        Delay, s, >= 0.
    h : float
        Base step, s.

    Returns
    -------
    int

    """
    n = float(delay) / float(h)
    whole = round(n)
    steps = whole if abs(n - whole) <= 1e-9 * max(1.0, n) else math.ceil(n)
    return max(1, int(steps))


class LinkSchedule:
    """The down windows of all links of a channel, as intervals of constant link states.

    Parameters
    ----------
    links : sequence of Link
        The channel's links, in order.

    Attributes
    ----------
    thresholds : list of float
        Sorted switch times (s, less ``TIME_EPS``); between two of them no link changes.

    """

    def __init__(self, links: Sequence[Link]) -> None:
        windows = [(i, a, b) for i, k in enumerate(links) for a, b in k.down]
        self.n_links = len(links)
        self.link = np.asarray([w[0] for w in windows], dtype=np.intp)
        self.start = np.asarray([w[1] for w in windows], dtype=float)
        self.end = np.asarray([w[2] for w in windows], dtype=float)
        self.thresholds = sorted({x - TIME_EPS for _, a, b in windows for x in (a, b)
                                  if math.isfinite(x)})
        self._cache: dict[int, np.ndarray] = {}

    def interval(self, t: float) -> int:
        """The index of the interval of constant link states that holds ``t`` (s)."""
        return bisect.bisect_right(self.thresholds, t)

    def down(self, t: float) -> np.ndarray:
        """Which links are down at ``t`` (s): bool array, shape (n_links,); do not write."""
        key = self.interval(t)
        mask = self._cache.get(key)
        if mask is None:
            mask = np.zeros(self.n_links, dtype=bool)
            on = (t >= self.start - TIME_EPS) & ~(t >= self.end - TIME_EPS)
            mask[self.link[on]] = True
            self._cache[key] = mask
        return mask
