"""The channel's views of the master's signal buffers, cached once the block is bound."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from cosim_formation.blocks.channel.layout import ChannelLayout
from cosim_formation.errors import DiagramError
from cosim_formation.master.block import stack_views


@dataclass(frozen=True)
class PortViews:
    """Input and output views of a bound channel.

    Attributes
    ----------
    own : list of (int, int, list of ndarray)
        Per sender that is a tracked origin: its node, its origin index and its input
        view of each stream (shape (size_j,)).
    values : list of ndarray or None
        Per group: the taps' held-sample outputs, shape (n_taps, size).
    ages : list of ndarray or None
        Per group: the taps' age outputs (s), shape (n_taps, n_streams of the group).

    """

    own: list[tuple[int, int, list[np.ndarray]]]
    values: list[np.ndarray | None]
    ages: list[np.ndarray | None]


def port_views(name: str, layout: ChannelLayout, u: Mapping[str, np.ndarray],
               y: Mapping[str, np.ndarray]) -> PortViews:
    """Collect the views of a bound channel (``u``, ``y``: the block's port views)."""
    streams = layout.streams
    own = [(node, o, [u[f"{layout.vehicles[node]}__{s.name}"] for s in streams])
           for node, o in layout.own]
    values, ages = [], []
    for g in layout.groups:
        names = [f"{r}__{o}__{streams[j].name}" for r, o in layout.taps for j in g.streams]
        first = names[::len(g.streams)]
        group_values = stack_views([y[n] for n in first], width=g.size)
        group_ages = stack_views([y[n + "_age"] for n in first], width=len(g.streams))
        if names and (group_values is None or group_ages is None):  # pragma: no cover
            raise DiagramError(f"block {name!r}: the outputs are not laid out "
                               "side by side in declaration order")
        values.append(group_values)
        ages.append(group_ages)
    return PortViews(own=own, values=values, ages=ages)
