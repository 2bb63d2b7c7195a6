"""The formation geometry: each follower's desired separation from the leader.

The separations switch at given times (paper Figs. 6-7).
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cosim_formation.blocks.sources.parameters import formation_form
from cosim_formation.blocks.sources.timefunctions import TIME_EPS
from cosim_formation.blocks.units import OUTPUT_UNITS
from cosim_formation.errors import BlockParameterError
from cosim_formation.master.block import Block, Port
from cosim_formation.master.forms import CoreForm


class FormationGeometry(Block):
    """Writes the separation d_i (shape (3,), m) of each follower from the leader.

    Parameters
    ----------
    name : str
        Block name.
    schedule : sequence of (float, mapping of str to array_like)
        Switching times (s, increasing, the first usually 0) with the separations that
        hold from then on: follower name -> (x, y, z) in m. Before the first time, and for
        a follower a switch does not name, the previous separation holds; each follower
        must be named at the first time.

    Outputs: one port per follower, named after it, shape (3,), m.

    """

    def __init__(self, name: str, *,
                 schedule: Sequence[tuple[float, Mapping[str, Sequence[float]]]]) -> None:
        if not schedule:
            raise BlockParameterError(f"block {name!r}: the schedule is empty")
        followers = list(schedule[0][1])
        super().__init__(name, outputs=[Port(f, (3,), OUTPUT_UNITS) for f in followers])
        times = [float(t) for t, _ in schedule]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise BlockParameterError(f"block {name!r}: switching times must increase strictly")
        table = np.empty((len(schedule), len(followers), 3))
        current = {f: np.asarray(schedule[0][1][f], dtype=float) for f in followers}
        for row, (_, separations) in enumerate(schedule):
            unknown = set(separations) - set(followers)
            if unknown:
                raise BlockParameterError(f"block {name!r}: unknown followers {sorted(unknown)}")
            for f, value in separations.items():
                current[f] = np.asarray(value, dtype=float).reshape(3)
            table[row] = [current[f] for f in followers]
        self.followers = tuple(followers)
        self.times = tuple(times)
        self.table = table
        #: a row is in force from its time less TIME_EPS on (the comparison of ``active``)
        self._thresholds = [time - TIME_EPS for time in times]

    def on_bind(self) -> None:
        """Cache the views."""
        self._views = [self.y[f] for f in self.followers]
        self._written = -1
        self._until = -math.inf

    def initialize(self, t0: float) -> None:
        """Write the outputs again at the first step."""
        self._written = -1
        self._until = -math.inf

    def output(self, t: float) -> None:
        """Write the separations in force at ``t`` (only when they change: outputs hold)."""
        if self._written >= 0 and t < self._until:
            return
        row = max(0, bisect.bisect_right(self._thresholds, t) - 1)  # the row in force
        nxt = row + 1
        self._until = self._thresholds[nxt] if nxt < len(self.times) else math.inf
        if row == self._written:
            return
        current = self.table[row]
        for i, view in enumerate(self._views):
            view[...] = current[i]
        self._written = row

    def schedule(self) -> list[tuple[float, dict[str, list[float]]]]:
        """The schedule with every follower's separation in every row."""
        return [(t, {f: self.table[r, i].tolist() for i, f in enumerate(self.followers)})
                for r, t in enumerate(self.times)]

    def core_form(self, *, step: float) -> CoreForm:
        """The source core holding this schedule's rows."""
        return formation_form(self.name, self.schedule(), self.followers, step=step)


def formation_schedule(formation: object) -> list[tuple[float, dict[str, Any]]]:
    """The schedule of a ``[formation]`` table: ``separation`` at 0 s, then each switch.

    Parameters
    ----------
    formation : object
        With ``separation`` (follower -> (x, y, z), m) and ``switches`` (each with ``time``,
        s, and ``separation``), as the scenario schema has.

    Returns
    -------
    list of (float, dict)
        The ``schedule`` of :class:`FormationGeometry`.

    """
    f: Any = formation
    return [(0.0, dict(f.separation)), *((s.time, dict(s.separation)) for s in f.switches)]
