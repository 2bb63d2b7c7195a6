"""The channel's steady-state fast path: exact, with a few numpy calls per step.

Why it is exact
---------------
The channel's bookkeeping (time stamps, the node each sample came via, the rings of
packets in flight, the counters) never depends on the values carried: a held sample is
always the origin's own sample of the step it is stamped with (or the initial value, for a
node that never received one). When no link loses packets and every link sends at every
step, one step of the bookkeeping is a function F of the state and of the two link-state
masks (at t_k and at t_{k+1}) only, and it commutes with the *shift* that adds one step to
every stamp of real data (held stamps of nodes that received data, ring stamps >= 0, the
senders' stamps of the packets in flight) and turns the rings by one slot. So when the
state after a step is the shift of the state before it, and the masks stay the same, every
later state is that state shifted once per step: every receiver's sample of an origin keeps
its age, and its value is the origin's sample of that many steps ago. Packets in flight
that are older than the sample their receiver holds are never taken (held stamps never
decrease) and change nothing but their own ring slots: the comparison leaves them out, so
the fast path need not wait for them to arrive.

:class:`SteadyPath` works on the channel's
:class:`~cosim_formation.blocks.channel.state.ChannelState` and reads its layout. It
watches for that (comparing the state with a probe of the state taken one step earlier,
every ``CHECK_EVERY`` steps), then, until the masks are about to change, keeps
only a ring of each tracked origin's own samples and writes each tap's output from it.
When it leaves the fast path (a link switch ahead, a snapshot or the statistics asked for)
it rebuilds the full state, bit for bit what stepping would have given: the held samples
and the packets sent on the fast path as shifts of those of the step it entered at, the
older packets as they were (no longer in flight once arrived), the loss generator advanced
by the draws it skipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim_formation.blocks.channel.layout import ChannelLayout
from cosim_formation.blocks.channel.ports import PortViews
from cosim_formation.blocks.channel.state import ChannelState

#: steps between two checks for a steady state
CHECK_EVERY = 8
#: largest number of random numbers drawn at once when skipped draws are caught up
_DRAW_CHUNK = 1 << 20
#: about the most values rebuilt at once when the rings are rebuilt on leaving
_REBUILD_VALUES = 1 << 21


@dataclass
class _Probe:
    """What the steadiness check compares, of the state after step ``step - 1``."""

    step: int
    key: int
    stamp: list[np.ndarray]
    via: list[np.ndarray]
    ok: list[np.ndarray]
    ring_stamp: list[np.ndarray]  # live stamps only (see _live_stamps)
    counts: np.ndarray
    relayed_steps: np.ndarray


def _live_stamps(layout: ChannelLayout, state: ChannelState, index: int) -> np.ndarray:
    """The group's ring stamps with the packets that can never be taken set to -1.

    A packet older than the sample its receiver already holds is never taken (a receiver's
    stamps never decrease), so it changes nothing but its own slot of the ring.
    """
    ring_stamp = state.rings[index].stamp
    held = state.stamp[index][layout.receiver]                 # (n_links, nt)
    return np.where(ring_stamp < held[None], -1, ring_stamp)


def _live_shifted(layout: ChannelLayout, state: ChannelState, index: int,
                  probe: np.ndarray) -> bool:
    """Tell whether the live ring stamps are those of ``probe`` shifted by one step.

    Shifted: the ring turned by one slot and every stamp >= 0 one step later. Compared a
    block of ring slots at a time (the ring holds D_max slots of every link).
    """
    ring_stamp = state.rings[index].stamp
    held = state.stamp[index][layout.receiver][None]
    length = ring_stamp.shape[0]
    step = max(1, _REBUILD_VALUES // max(1, ring_stamp[0].size))
    for first in range(0, length, step):
        last = min(length, first + step)
        here = ring_stamp[first:last]
        live = np.where(here < held, -1, here)
        before = np.take(probe, np.arange(first - 1, last - 1) % length, axis=0)
        if not np.array_equal(live, np.where(before >= 0, before + 1, before)):
            return False
    return True


class SteadyPath:
    """The fast path of one channel.

    Parameters
    ----------
    layout : ChannelLayout
        The channel's layout (no loss on any link, every link sending every step).

    Attributes
    ----------
    active : bool
        True while on the fast path (the channel's state then is that of step
        ``entered``; ``step`` is the step the fast path has reached).
    entries : int
        Times the fast path was taken (for tests and benchmarks).

    """

    def __init__(self, layout: ChannelLayout) -> None:
        self.layout = layout
        self.entries = 0
        nt = len(layout.tracked)
        # per group: (nt, 2H, size) samples of each tracked origin, written twice (rows
        # k % H and k % H + H) so that a window of H rows never wraps
        self.length = [4 * g.length + 4 for g in layout.groups]
        self.hist = [np.zeros((nt, 2 * n, g.size)) for n, g in
                     zip(self.length, layout.groups, strict=True)]
        self.pairs = [h.reshape(nt, 2, n, h.shape[2]) for h, n in
                      zip(self.hist, self.length, strict=True)]
        self.flat = [h.reshape(nt * 2 * n, h.shape[2]) for h, n in
                     zip(self.hist, self.length, strict=True)]
        self.reset()

    def reset(self) -> None:
        """Leave the fast path and forget the probe (a new run, a restored state)."""
        self.active = False
        self.probe: _Probe | None = None
        self.entered = 0
        self.step = 0
        self.end = 0
        self.valid_from: int | None = None  # first step kept in the history rings
        self.taps: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self.own: list[tuple[int, list[tuple[np.ndarray, np.ndarray]]]] = []
        self.count_step = np.zeros(0, dtype=np.int64)
        self.relayed_step = np.zeros(0, dtype=np.int64)

    def takes(self, k: int) -> bool:
        """Tell whether the update of step ``k`` can be taken on the fast path."""
        return self.active and k == self.step and k + 1 < self.end

    # --- samples of the tracked origins ------------------------------------------------
    def record(self, state: ChannelState, ports: PortViews, k: int) -> None:
        """Keep the tracked origins' own samples of step ``k`` (after the exact send)."""
        if self.valid_from is None:
            self.valid_from = k
        for index, pairs in enumerate(self.pairs):
            m = k % self.length[index]
            held = state.held[index]
            for node, o, _ in ports.own:
                pairs[o][:, m] = held[node, o]

    def push(self, k: int) -> None:
        """Fast update of step ``k``: keep the origins' samples; nothing else moves."""
        for n, targets in self.own:
            m = k % n
            for rows, view in targets:
                rows[:, m] = view
        self.step = k + 1

    def output(self, k: int) -> None:
        """Write every tap's sample at step ``k`` (the ages do not change)."""
        for n, base, rows, flat, values in self.taps:
            np.add(base, k % n, out=rows)
            np.take(flat, rows, axis=0, out=values, mode="clip")

    # --- entering -----------------------------------------------------------------------
    def watch(self, state: ChannelState, ports: PortViews, k: int, *, t0: float) -> None:
        """After the exact update of step ``k``: enter the fast path when steady.

        Parameters
        ----------
        state : ChannelState
            The state after the update (of step k + 1).
        ports : PortViews
            The bound channel's views.
        k : int
            The step just taken.
        t0 : float
            Start time, s.

        """
        layout = self.layout
        key = layout.schedule.interval(t0 + (k + 1) * layout.h)
        probe = self.probe
        state_step = k + 1
        if probe is not None and probe.step == k and probe.key == key \
                and self._shifted(state, probe):
            end = layout.schedule.interval_end(state_step, key, t0=t0, h=layout.h)
            if end > state_step + 1 and self._fits(state, state_step) \
                    and self._taps_live(state):
                self._enter(state, ports, state_step, end, probe)
                self.probe = None
                return
        if state_step % CHECK_EVERY == 0:
            self.probe = _Probe(
                step=state_step, key=key,
                stamp=[s.copy() for s in state.stamp], via=[v.copy() for v in state.via],
                ok=[ring.ok.copy() for ring in state.rings],
                ring_stamp=[_live_stamps(layout, state, i) for i in range(len(state.rings))],
                counts=state.counts.copy(), relayed_steps=state.relayed_steps.copy())

    def _shifted(self, state: ChannelState, probe: _Probe) -> bool:
        for index, ring in enumerate(state.rings):
            via = state.via[index]
            if not np.array_equal(via, probe.via[index]):
                return False
            if not np.array_equal(state.stamp[index], probe.stamp[index] + (via >= 0)):
                return False
            if not np.array_equal(ring.ok, np.roll(probe.ok[index], 1, axis=0)):
                return False
            if not _live_shifted(self.layout, state, index, probe.ring_stamp[index]):
                return False
        return True

    def _fits(self, state: ChannelState, state_step: int) -> bool:
        """The samples the state refers to are still in the history ring.

        Those are the held samples, and the samples of the packets sent on the fast path:
        the packets of step ``state_step - 1`` shifted by up to one ring length.
        """
        layout = self.layout
        valid_from = self.valid_from or 0
        for index, group in enumerate(layout.groups):
            n = self.length[index]
            live = state.via[index] >= 0
            if live.any():
                first = int(state.stamp[index][live].min())
                if state_step - first >= n - 1 or first < valid_from:
                    return False
            carried = self._last_sent(state, index, state_step)[1]
            src = carried[carried >= 0]
            if src.size:
                first = int(src.min())
                if state_step + group.length - first >= n - 1 or first < valid_from:
                    return False
        return True

    def _last_sent(self, state: ChannelState, index: int, state_step: int
                   ) -> tuple[np.ndarray, np.ndarray]:
        """The packets each link sent at step ``state_step - 1``.

        Returns ok (n_links,) and the stamp carried (-1: none, (n_links, nt)), as views of
        the rings.
        """
        group, ring = self.layout.groups[index], state.rings[index]
        slots = group.slots[(state_step - 1) % group.length]
        links = self.layout.link_index
        return ring.ok[slots, links], ring.stamp[slots, links]

    def _taps_live(self, state: ChannelState) -> bool:
        r, o = self.layout.tap_receiver, self.layout.tap_origin
        return all(bool((via[r, o] >= 0).all()) for via in state.via)

    def _enter(self, state: ChannelState, ports: PortViews, state_step: int, end: int,
               probe: _Probe) -> None:
        layout = self.layout
        self.active = True
        self.entries += 1
        self.entered = self.step = state_step
        self.end = end
        self.count_step = state.counts - probe.counts
        self.relayed_step = state.relayed_steps - probe.relayed_steps
        # per group: the history rows each tap reads at a step k: base + k % n
        self.taps = []
        for index, n in enumerate(self.length):
            values = ports.values[index]
            assert values is not None
            stamp = state.stamp[index][layout.tap_receiver, layout.tap_origin]
            offset = (stamp - state_step) % n                 # row of step 0, mod n
            # a tap reads history row base + k % n at step k (computed then: a table of
            # every step's rows would take n x n_taps, quadratic in a large formation)
            base = (layout.tap_origin * 2 * n + offset).astype(np.intp)
            self.taps.append((n, base, np.empty_like(base), self.flat[index], values))
        # per group: (both copies of each own origin's rows and columns, input view)
        own_parts = self._own_parts(ports)
        self.own = [(n, [(self.pairs[index][o][:, :, cols], view) for o, parts in own_parts
                         for cols, view in parts[index]])
                    for index, n in enumerate(self.length)]

    def _own_parts(self, ports: PortViews
                   ) -> list[tuple[int, list[list[tuple[slice, np.ndarray]]]]]:
        """Per own origin: per group, (columns, input view) pairs, merged when adjacent."""
        out = []
        for _, o, views in ports.own:
            per_group = []
            for group in self.layout.groups:
                parts = [(cols, views[j]) for j, cols in zip(group.streams, group.columns,
                                                             strict=True)]
                merged = _adjacent(parts, group.size)
                per_group.append([(slice(0, group.size), merged)] if merged is not None
                                 else parts)
            out.append((o, per_group))
        return out

    # --- leaving ------------------------------------------------------------------------
    def leave(self, state: ChannelState) -> None:
        """Rebuild in ``state`` the exact state of step ``self.step``; leave the fast path."""
        if not self.active:
            return
        layout = self.layout
        steps = self.step - self.entered
        self.active = False
        if steps == 0:
            return
        for index, n in enumerate(self.length):
            hist = self.hist[index]
            via, stamp, held = state.via[index], state.stamp[index], state.held[index]
            live = via >= 0
            self._rebuild_rings(state, index, live[layout.sender])
            stamp += steps * live
            nodes, origins = np.nonzero(live)
            held[nodes, origins] = hist[origins, stamp[nodes, origins] % n]
        state.counts += steps * self.count_step
        state.relayed_steps += steps * self.relayed_step
        draws = steps * len(layout.links)
        while draws > 0:
            chunk = min(draws, _DRAW_CHUNK)
            state.rng.random(chunk)
            draws -= chunk

    def _rebuild_rings(self, state: ChannelState, index: int,
                       sender_live: np.ndarray) -> None:
        """The group's rings at step ``self.step``, from those of step ``self.entered``.

        The packets sent on the fast path (steps e .. K-1, at most one ring length of them)
        are those of step e - 1 shifted (a sender's stamp moves on when it holds real data,
        ``sender_live``, shape (n_links, nt)); the older packets stay as they are, except
        that those that arrived (steps e+1 .. K) are no longer in flight.
        """
        layout = self.layout
        group, ring = layout.groups[index], state.rings[index]
        e, K, L, n = self.entered, self.step, group.length, self.length[index]
        hist = self.hist[index]
        ok, ring_stamp = (a.copy() for a in self._last_sent(state, index, e))
        ring.ok[np.arange(e + 1, min(K, e + L) + 1) % L] = False
        links = layout.link_index[None, :]
        rel_links, rel_origins = layout.relayed_link, layout.relayed_origin
        pairs = np.arange(rel_links.size)[None, :]
        # the sent steps a chunk at a time: the temporaries stay near _REBUILD_VALUES values
        # however long the ring (it holds D_max steps of packets of every link)
        chunk = max(1, _REBUILD_VALUES // max(1, ring_stamp.size + rel_links.size * group.size))
        for first in range(max(e, K - L), K, chunk):
            sent = np.arange(first, min(first + chunk, K))          # (c,)
            delta = (sent - (e - 1))[:, None, None]                 # (c, 1, 1)
            slots = group.slots[sent % L]                           # (c, n_links)
            ring.ok[slots, links] = ok[None, :] & (sent[:, None] + group.steps[None, :] > K)
            stamps = np.where(ring_stamp >= 0, ring_stamp + delta, -1)
            ring.stamp[slots, links] = stamps
            rel = stamps[:, rel_links, rel_origins]                 # (c, n_relayed)
            ring.value[slots[:, rel_links], pairs] = np.where(
                rel[..., None] >= 0, hist[rel_origins[None, :], np.maximum(rel, 0) % n], 0.0)
        # the origins' own samples of the steps the fast path ran (the older ones are kept)
        steps = np.arange(max(e, K - L), K)
        state.samples[index][:, steps % L] = hist[:, steps % n]

def _root(array: np.ndarray) -> np.ndarray:
    while isinstance(array.base, np.ndarray):
        array = array.base
    return array


def _adjacent(parts: list[tuple[slice, np.ndarray]], size: int) -> np.ndarray | None:
    """One ``(size,)`` view over the parts when they lie side by side in one buffer."""
    first = parts[0][1]
    root = _root(first)
    start = first.__array_interface__["data"][0]
    for cols, view in parts:
        if _root(view) is not root or not view.flags.c_contiguous or \
                view.__array_interface__["data"][0] != start + 8 * cols.start:
            return None
    offset = start - root.__array_interface__["data"][0]
    if offset + 8 * size > root.nbytes:
        return None
    merged = np.ndarray((size,), dtype=np.float64, buffer=root, offset=offset)
    merged.flags.writeable = False
    return merged
