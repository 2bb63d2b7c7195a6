"""The channel's fast path with packet loss: the exact bookkeeping, a block of steps at once.

Why it is exact
---------------
The bookkeeping (time stamps, the node each sample came via, the rings of packets in
flight, the counters) never depends on the values carried: a held sample is the origin's
own sample of its stamp, or the initial value. Every packet delivered at step k + 1 was
sent at step k + 1 - D, D >= ``Dmin`` (the least delay of any link and group). So for the
updates of the steps k0 .. k0 + B - 1 with B < Dmin, every packet that arrives was sent
before k0 and is already in the rings: the arrivals of the whole block are known when it
starts, and so are the loss draws (``B`` draws of one uniform number per link, taken as
one ``(B, n_links)`` draw: the same numbers in the same order). When the link states do
not change during the block (the down masks at t_k and t_{k+1} are those of one interval
of the schedule), the whole block is computed with a fixed number of numpy operations
over arrays of shape (B, ...):

- a receiver's stamp after each step is the running maximum (over the steps, and over its
  incoming links) of the stamps that arrive, valid ones only (delivered, carried, and for
  ``"shortest"`` from the next hop);
- which packet was taken, round after round as the exact stepper takes them, is found by
  replaying the rounds (the q-th incoming link of every receiver) over all steps of the
  block at once, from the stamps before each step: a packet is taken when it is newer
  than what its receiver holds, or as new and direct. Its node (``via``) and the row of
  its value are carried forward to the following steps;
- the taps' outputs at each step are rows of a table of the values that can be held
  during the block (those held at its start, the origins' own samples that direct links
  deliver, and the relayed values of the packets arriving in it);
- the packets sent during the block (their stamps and flags) follow from the stamps and
  nodes of each step; their relayed values and the origins' own samples of the block are
  written when the block is applied.

The channel's state stays that of the block's start while the block runs; it is brought to
the exact state of any step of the block (:meth:`LossyPath.leave`: the block's prefix is
applied, the generator replayed to the draws of that prefix) at the block's end, for a
snapshot and for the statistics. A block is taken only when every link sends at every
step and ``Dmin - 1`` is at least :data:`MIN_BLOCK` steps; otherwise the exact stepper
steps, as it does at the steps where a link goes down or comes back up.
``COSIM_FORMATION_CHANNEL_BLOCKS=off`` keeps the exact stepper (the tested reference).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim_formation.blocks.channel.exact import relayed_values, update_routes
from cosim_formation.blocks.channel.layout import ChannelLayout
from cosim_formation.blocks.channel.ports import PortViews
from cosim_formation.blocks.channel.state import COUNTERS, ChannelState

_SENT, _DELIVERED, _LOST, _DOWN, _RELAYED = range(len(COUNTERS))

#: fewest steps in a block (fewer: the exact stepper steps)
MIN_BLOCK = 4
#: most steps in a block (bounds the block's arrays)
MAX_BLOCK = 512
#: environment variable: "off" keeps the exact stepper with loss
ENV = "COSIM_FORMATION_CHANNEL_BLOCKS"


def enabled() -> bool:
    """False when ``COSIM_FORMATION_CHANNEL_BLOCKS=off`` (or ``0``)."""
    return os.environ.get(ENV, "").strip().lower() not in ("off", "0")


@dataclass
class _GroupBlock:
    """One group's bookkeeping over a block of B steps (k0 .. k0 + B).

    Rows ``i`` of the ``(B + 1, ...)`` arrays are the step ``k0 + i``, after its
    deliveries (row 0: the state at the start). Own entries (an origin's own sample at its
    node) are not tracked there: they are the step's input (see ``own``).
    """

    stamp: np.ndarray      # (B + 1, n, nt), int64
    via: np.ndarray        # (B + 1, n, nt), int64
    rows: np.ndarray       # (B + 1, n, nt), intp: row of the held value in ``table``
    table: np.ndarray      # (n * nt + nt * L + B * n_relayed, size)
    tap_rows: np.ndarray   # (B + 1, n_taps), intp
    ages: np.ndarray       # (B + 1, n_taps, 1), s
    arrivals: np.ndarray   # (B,), ring slots of the arrivals of the block's steps
    arrived_down: np.ndarray   # (B, n_links), bool: arrived while its link was down
    delivered: np.ndarray      # (B, n_links), bool
    relayed_links: np.ndarray  # (B, n_links), int64: relayed samples taken per step
    own: np.ndarray        # (B, n_own, size): the own origins' inputs of each step
    own_parts: list[list[tuple[slice, np.ndarray]]]  # per own origin: (columns, view)
    values: np.ndarray | None
    age_view: np.ndarray | None


class LossyPath:
    """The block fast path of one channel (links that lose packets).

    Parameters
    ----------
    layout : ChannelLayout
        The channel's layout (every link sending at every step).

    Attributes
    ----------
    active : bool
        True while a block runs (the channel's state then is that of step ``entered``;
        ``step`` is the step the block has reached, at most ``end``).
    blocks : int
        Blocks taken (for tests and benchmarks).

    """

    def __init__(self, layout: ChannelLayout) -> None:
        self.layout = layout
        self.blocks = 0
        least = min((int(g.steps.min()) for g in layout.groups if g.steps.size), default=1)
        self.longest = min(MAX_BLOCK, least - 1)
        self.reset()

    def reset(self) -> None:
        """Forget any block (a new run, a restored state)."""
        self.active = False
        self.entered = self.step = self.end = 0
        self.groups: list[_GroupBlock] = []
        self.ok = np.zeros((0, len(self.layout.links)), dtype=bool)
        self.down = np.zeros(len(self.layout.links), dtype=bool)
        self.rng_state: dict[str, Any] | None = None

    @property
    def usable(self) -> bool:
        """Tell whether blocks can be long enough to be taken at all."""
        return self.layout.every_step and bool(self.layout.taps) \
            and self.longest >= MIN_BLOCK

    def takes(self, k: int) -> bool:
        """Tell whether the update of step ``k`` belongs to the running block."""
        return self.active and k == self.step and k < self.end

    # --- running ------------------------------------------------------------------------
    def push(self, k: int) -> None:
        """The update of step ``k`` inside the block: keep the own origins' inputs."""
        i = k - self.entered
        for g in self.groups:
            row = g.own[i]
            for n, parts in enumerate(g.own_parts):
                for cols, view in parts:
                    row[n, cols] = view
        self.step = k + 1

    def output(self, k: int) -> bool:
        """Write every tap's sample and age at step ``k``; False when ``k`` is not in it."""
        i = k - self.entered
        if not 0 <= i <= self.step - self.entered:
            return False
        for g in self.groups:
            assert g.values is not None and g.age_view is not None
            np.take(g.table, g.tap_rows[i], axis=0, out=g.values)
            g.age_view[...] = g.ages[i]
        return True

    # --- entering -----------------------------------------------------------------------
    def enter(self, state: ChannelState, ports: PortViews, k: int, *, t0: float) -> bool:
        """Start a block at the update of step ``k`` when one fits; tell whether it did."""
        layout = self.layout
        h = layout.h
        t = t0 + k * h
        key = layout.schedule.interval(t)
        end = layout.schedule.interval_end(k, key, t0=t0, h=h)
        steps = min(self.longest, end - k - 1)
        if steps < MIN_BLOCK:
            return False
        if layout.relay == "shortest":
            update_routes(layout, state, t)
        self.down = layout.schedule.down(t)
        self.rng_state = dict(state.rng.bit_generator.state)
        uniform = state.rng.random((steps, len(layout.links)))
        self.ok = ~self.down[None, :] & ~(uniform < layout.loss[None, :])
        self.groups = [self._group(state, ports, index, k, steps)
                       for index in range(len(layout.groups))]
        self.active = True
        self.blocks += 1
        self.entered = self.step = k
        self.end = k + steps
        return True

    def _group(self, state: ChannelState, ports: PortViews, index: int, k0: int,
               steps: int) -> _GroupBlock:
        layout = self.layout
        group, ring = layout.groups[index], state.rings[index]
        n, nt = len(layout.vehicles), len(layout.tracked)
        stamp0, via0, held0 = state.stamp[index], state.via[index], state.held[index]
        arrivals = (k0 + 1 + np.arange(steps)) % group.length
        arrived = ring.ok[arrivals]                                   # (B, n_links)
        arrived_down = arrived & self.down[None, :]
        delivered = arrived & ~self.down[None, :]
        new = np.where(delivered[:, :, None], ring.stamp[arrivals], -1)  # (B, n_links, nt)
        if layout.relay == "shortest":
            accept = state.accept_from[index][layout.receiver] == layout.sender[:, None]
            new = np.where(accept[None], new, -1)
        length, n_relayed = group.length, len(layout.relayed_link)
        base_samples, base_relayed = n * nt, n * nt + nt * length

        def rows_of(b: np.ndarray, link: np.ndarray, o: np.ndarray) -> np.ndarray:
            """Table row of the value that ``link`` delivers of origin ``o`` at block step b."""
            sent = k0 + 1 + b - group.steps[link]          # a direct packet's stamp
            return np.where(layout.direct[link, o], base_samples + o * length + sent % length,
                            base_relayed + b * n_relayed + layout.pair_index[link, o])

        stamp, via, rows, relayed = _takes(layout, new, stamp0, via0, rows_of)
        table = np.concatenate([
            held0.reshape(n * nt, group.size),
            state.samples[index].reshape(nt * length, group.size),
            ring.value[arrivals].reshape(steps * n_relayed, group.size)])
        r, o = layout.tap_receiver, layout.tap_origin
        tap_stamp = stamp[:, r, o]
        ages = ((k0 + np.arange(steps + 1))[:, None] - tap_stamp) * layout.h
        return _GroupBlock(
            stamp=stamp, via=via, rows=rows, table=table, tap_rows=rows[:, r, o],
            ages=ages[:, :, None], arrivals=arrivals, arrived_down=arrived_down,
            delivered=delivered, relayed_links=relayed,
            own=np.empty((steps, len(ports.own), group.size)),
            own_parts=[[(cols, views[j]) for j, cols in zip(group.streams, group.columns,
                                                            strict=True)]
                       for _, _, views in ports.own],
            values=ports.values[index], age_view=ports.ages[index])

    # --- leaving ------------------------------------------------------------------------
    def leave(self, state: ChannelState) -> None:
        """Bring ``state`` to the exact state of step ``self.step``; end the block."""
        if not self.active:
            return
        self.active = False
        done = self.step - self.entered
        layout = self.layout
        if done < self.end - self.entered:
            assert self.rng_state is not None
            state.rng.bit_generator.state = self.rng_state
            state.rng.random(done * len(layout.links))
        if done == 0:
            return
        ok = self.ok[:done]
        counts = state.counts
        counts[:, :, _SENT] += done
        counts[:, :, _DOWN] += (done * self.down)[:, None]
        counts[:, :, _LOST] += (~self.down[None, :] & ~ok).sum(axis=0)[:, None]
        for index, g in enumerate(self.groups):
            self._apply(state, index, g, done)
        self.groups = []

    def _apply(self, state: ChannelState, index: int, g: _GroupBlock, done: int) -> None:
        layout = self.layout
        group, ring = layout.groups[index], state.rings[index]
        streams = group.streams
        counts = state.counts
        counts[:, streams, _DOWN] += g.arrived_down[:done].sum(axis=0)[:, None]
        counts[:, streams, _DELIVERED] += g.delivered[:done].sum(axis=0)[:, None]
        counts[:, streams, _RELAYED] += g.relayed_links[:done].sum(axis=0)[:, None]
        r, o, origin = layout.tap_receiver, layout.tap_origin, layout.tap_origin_node
        v = g.via[:done, r, o]
        state.relayed_steps[:, streams] += ((v >= 0) & (v != origin)).sum(axis=0)[:, None]
        # the held samples of every step of the block, own origins' inputs included
        held = g.table[g.rows[:done + 1]]                          # (done + 1, n, nt, size)
        stamp, via = g.stamp[:done + 1].copy(), g.via[:done + 1].copy()
        for n, (node, own_o) in enumerate(layout.own):
            held[1:, node, own_o] = g.own[:done, n]
            stamp[:, node, own_o] = self.entered - 1 + np.arange(done + 1)
            via[:, node, own_o] = node
        stamp[0] = state.stamp[index]
        via[0] = state.via[index]
        held[0] = state.held[index]
        # what each step sent: the state after its own samples were set (rows i + 1 for
        # the own entries, rows i otherwise)
        sent_stamp, sent_via = stamp[:done].copy(), via[:done].copy()
        sent_held = held[:done].copy()
        for node, own_o in layout.own:
            sent_stamp[:, node, own_o] = stamp[1:, node, own_o]
            sent_via[:, node, own_o] = node
            sent_held[:, node, own_o] = held[1:, node, own_o]
        ring.ok[g.arrivals[:done]] = False
        sender, receiver = layout.sender, layout.receiver
        ok = self.ok[:done]
        carry = layout.carry[None] & (sent_via[:, sender] >= 0) & ok[:, :, None]
        if layout.relay == "shortest":
            carry &= (state.accept_from[index][receiver] == sender[:, None])[None]
        slots = group.slots[(self.entered + np.arange(done)) % group.length]
        links = layout.link_index[None, :]
        ring.ok[slots, links] = ok
        ring.stamp[slots, links] = np.where(carry, sent_stamp[:, sender], -1)
        ring.value[slots[:, layout.relayed_link], np.arange(len(layout.relayed_link))[None]] \
            = relayed_values(layout, sent_held, carry)
        rows = (self.entered + np.arange(done)) % group.length  # done < length: no repeats
        for n, (_, own_o) in enumerate(layout.own):
            state.samples[index][own_o, rows] = g.own[:done, n]
        state.stamp[index][...] = stamp[done]
        state.via[index][...] = via[done]
        state.held[index][...] = held[done]


def _takes(layout: ChannelLayout, new: np.ndarray, stamp0: np.ndarray, via0: np.ndarray,
           rows_of: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stamps, nodes and value rows after each step of a block, and relayed takes.

    Parameters
    ----------
    layout : ChannelLayout
        The channel's layout.
    new : ndarray, shape (B, n_links, nt)
        The stamp each link delivers at each step of the block (-1: nothing valid).
    stamp0, via0 : ndarray, shape (n, nt)
        Stamps and nodes at the block's start.
    rows_of : callable
        ``rows_of(b, link, origin)``: the block table's row of the value ``link`` delivers
        of ``origin`` at block step ``b`` (arrays broadcast together).

    Returns
    -------
    stamp, via, rows : ndarray, shape (B + 1, n, nt)
        After each step (row 0: the start).
    relayed : ndarray, shape (B, n_links)
        Per step and link: samples of other origins taken (the ``relayed`` counter).

    """
    steps, n_links, nt = new.shape
    n = stamp0.shape[0]
    receiver, sender, direct = layout.receiver, layout.sender, layout.direct
    newest = np.full((steps, n, nt), -1, dtype=np.int64)
    for q in layout.rounds:
        newest[:, receiver[q]] = np.maximum(newest[:, receiver[q]], new[:, q])
    after = np.maximum(stamp0[None], np.maximum.accumulate(newest, axis=0))
    # the rounds of every step at once, from the stamps held before the step
    cur = np.concatenate([stamp0[None], after[:-1]])
    taken = np.full((steps, n, nt), -1, dtype=np.intp)
    relayed = np.zeros((steps, n_links), dtype=np.int64)
    for q in layout.rounds:
        r = receiver[q]
        arriving, held = new[:, q], cur[:, r]
        take = (arriving >= 0) & ((arriving > held) | ((arriving == held) & direct[q][None]))
        cur[:, r] = np.where(take, arriving, held)
        taken[:, r] = np.where(take, q[None, :, None], taken[:, r])
        relayed[:, q] = (take & ~direct[q][None]).sum(axis=2)
    # each step's last take, carried forward to the steps without one
    when = np.where(taken >= 0, np.arange(steps)[:, None, None], -1)
    when = np.maximum.accumulate(when, axis=0)
    last = np.take_along_axis(taken, np.maximum(when, 0), axis=0)
    origin = np.arange(nt)[None, None, :]
    row_of = rows_of(np.maximum(when, 0), last, origin)
    got = when >= 0
    via = np.where(got, sender[last], via0[None])
    rows0 = np.arange(n * nt, dtype=np.intp).reshape(n, nt)
    rows = np.where(got, row_of, rows0[None])
    return (np.concatenate([stamp0[None], after]), np.concatenate([via0[None], via]),
            np.concatenate([rows0[None], rows]).astype(np.intp), relayed)
