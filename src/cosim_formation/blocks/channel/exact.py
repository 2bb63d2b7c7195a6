"""The exact stepper: one step of sending and delivery on a :class:`ChannelState`.

This is the reference path: every step runs a fixed number of numpy operations over all
links, for any link states, loss and send rates. The channel's C core
(``channel_core.c``, the compiled loop's and the FMU's) is checked against it.
"""

from __future__ import annotations

import numpy as np

from cosim_formation.blocks.channel.layout import ChannelLayout, StreamGroup
from cosim_formation.blocks.channel.ports import PortViews
from cosim_formation.blocks.channel.routing import accept_from
from cosim_formation.blocks.channel.state import COUNTERS, ChannelState

_SENT, _DELIVERED, _LOST, _DOWN, _RELAYED = range(len(COUNTERS))


class ExactStepper:
    """Steps a channel state exactly.

    Parameters
    ----------
    layout : ChannelLayout
        The channel's layout.

    """

    def __init__(self, layout: ChannelLayout) -> None:
        self.layout = layout
        self._uniform = np.empty(len(layout.links))  # scratch for the loss draws

    def output(self, state: ChannelState, ports: PortViews, k: int) -> None:
        """Write every tap's held sample and its age (s) at step ``k``."""
        layout = self.layout
        r, o = layout.tap_receiver, layout.tap_origin
        for held, stamp, values, ages in zip(state.held, state.stamp, ports.values,
                                             ports.ages, strict=True):
            assert values is not None and ages is not None
            values[...] = held[r, o]
            ages[...] = ((k - stamp[r, o]) * layout.h)[:, None]

    def update(self, state: ChannelState, ports: PortViews, k: int, *, t0: float) -> None:
        """Send the packets of step ``k``, then deliver those that arrive at step k + 1.

        Parameters
        ----------
        state : ChannelState
            Advanced in place.
        ports : PortViews
            The bound channel's views (the senders' inputs are read).
        k : int
            The step, from the start time ``t0`` (s).
        t0 : float
            Start time, s.

        """
        layout = self.layout
        h = layout.h
        t_now = t0 + k * h
        _count_relayed_steps(layout, state)
        n_links = len(layout.links)
        sending = (np.ones(n_links, dtype=bool) if layout.every_step
                   else (k % layout.periods) == 0)
        if layout.every_step or sending.any():
            state.rng.random(out=self._uniform)
        down = layout.schedule.down(t_now)
        counts = state.counts
        counts[:, :, _SENT] += sending[:, None]
        counts[:, :, _DOWN] += (sending & down)[:, None]
        lost = sending & ~down & (self._uniform < layout.loss)
        counts[:, :, _LOST] += lost[:, None]
        ok = sending & ~down & ~lost
        shortest = layout.relay == "shortest"
        if shortest:
            update_routes(layout, state, t_now)
        for index, group in enumerate(layout.groups):
            _send(layout, state, ports, index, group, k, ok, shortest=shortest)
        down_next = layout.schedule.down(t0 + (k + 1) * h)
        for index, group in enumerate(layout.groups):
            _deliver(layout, state, index, group, k + 1, down_next, shortest=shortest)


def update_routes(layout: ChannelLayout, state: ChannelState, t: float) -> None:
    """Recompute the least-delay routes when the set of up links changed."""
    key = layout.schedule.interval(t)
    if key == state.route_key:
        return
    state.route_key = key
    up = ~layout.schedule.down(t)
    for group, accept in zip(layout.groups, state.accept_from, strict=True):
        accept_from(accept, layout.tracked, senders=layout.sender[up],
                    receivers=layout.receiver[up], steps=group.steps[up])


def _count_relayed_steps(layout: ChannelLayout, state: ChannelState) -> None:
    r, o, origin = layout.tap_receiver, layout.tap_origin, layout.tap_origin_node
    for group, via in zip(layout.groups, state.via, strict=True):
        v = via[r, o]
        relayed = (v >= 0) & (v != origin)
        state.relayed_steps[:, group.streams] += relayed[:, None]


def _send(layout: ChannelLayout, state: ChannelState, ports: PortViews, index: int,
          group: StreamGroup, k: int, ok: np.ndarray, *, shortest: bool) -> None:
    held, stamp, via = state.held[index], state.stamp[index], state.via[index]
    ring, samples = state.rings[index], state.samples[index]
    row = k % group.length
    for node, o, views in ports.own:
        for j, cols in zip(group.streams, group.columns, strict=True):
            held[node, o, cols] = views[j]
        samples[o, row] = held[node, o]
        stamp[node, o] = k
        via[node, o] = node
    sender = layout.sender
    slots = group.slots[row]
    links = layout.link_index
    ring.ok[slots, links] = ok
    carry = layout.carry & (via[sender] >= 0) & ok[:, None]
    if shortest:
        carry &= state.accept_from[index][layout.receiver] == sender[:, None]
    ring.stamp[slots, links] = np.where(carry, stamp[sender], -1)
    # the relayed pairs' packets carry their senders' held samples, 0 where not carried
    pairs, origins = layout.relayed_link, layout.relayed_origin
    ring.value[slots[pairs], np.arange(pairs.size)] = np.where(
        carry[pairs, origins, None], held[sender[pairs], origins, :], 0.0)


def carried_values(layout: ChannelLayout, state: ChannelState, index: int, slot: int,
                   links: np.ndarray, origins: np.ndarray, stamps: np.ndarray) -> np.ndarray:
    """The values that packets in ring slot ``slot`` carry.

    Parameters
    ----------
    layout : ChannelLayout
        The channel's layout.
    state : ChannelState
        The state holding the packets.
    index : int
        The group.
    slot : int
        Ring slot of the packets.
    links, origins, stamps : ndarray, shape (m,)
        Each value's link, origin and carried stamp (>= 0).

    Returns
    -------
    ndarray, shape (m, size)
        A direct pair's value is the origin's own sample of its stamp; a relayed pair's
        the one kept in the ring.

    """
    group = layout.groups[index]
    out = np.empty((links.size, group.size))
    direct = layout.direct[links, origins]
    out[direct] = state.samples[index][origins[direct], stamps[direct] % group.length]
    relayed = ~direct
    out[relayed] = state.rings[index].value[slot, layout.pair_index[links[relayed],
                                                                    origins[relayed]]]
    return out


def _deliver(layout: ChannelLayout, state: ChannelState, index: int, group: StreamGroup,
             k: int, down: np.ndarray, *, shortest: bool) -> None:
    ring = state.rings[index]
    m = k % group.length
    arrived = ring.ok[m]
    if not arrived.any():
        return
    counts = state.counts
    streams = group.streams
    counts[:, streams, _DOWN] += (arrived & down)[:, None]
    delivered = arrived & ~down
    counts[:, streams, _DELIVERED] += delivered[:, None]
    arrived[...] = False
    held, stamp, via = state.held[index], state.stamp[index], state.via[index]
    ring_stamp = ring.stamp[m]
    for q in layout.rounds:
        new = ring_stamp[q]
        valid = delivered[q][:, None] & (new >= 0)
        if not valid.any():
            continue
        r, s = layout.receiver[q], layout.sender[q]
        cur, came = stamp[r], via[r]
        direct = layout.direct[q]
        take = valid & ((new > cur) | ((new == cur) & direct & (came != s[:, None])))
        if shortest:
            take &= state.accept_from[index][r] == s[:, None]
        rows, origins = np.nonzero(take)
        if rows.size == 0:
            continue
        receivers, taken = r[rows], new[rows, origins]
        held[receivers, origins] = carried_values(layout, state, index, m, q[rows], origins,
                                                  taken)
        stamp[receivers, origins] = taken
        via[receivers, origins] = s[rows]
        relayed = ~direct[rows, origins]
        if relayed.any():
            for j in streams:
                np.add.at(counts, (q[rows[relayed]], j, _RELAYED), 1)
