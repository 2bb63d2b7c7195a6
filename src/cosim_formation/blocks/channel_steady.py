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

:class:`SteadyPath` watches for that (comparing the state with a snapshot taken one step
earlier, every ``CHECK_EVERY`` steps), then, until the masks are about to change, keeps
only a ring of each tracked origin's own samples and writes each tap's output from it.
When it leaves the fast path (a link switch ahead, a snapshot or the statistics asked for)
it rebuilds the full state, bit for bit what stepping would have given: the held samples
and the packets sent on the fast path as shifts of those of the step it entered at, the
older packets as they were (no longer in flight once arrived), the loss generator advanced
by the draws it skipped.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from cosim_formation.blocks.channel import Channel

#: steps between two checks for a steady state
CHECK_EVERY = 8
#: largest number of random numbers drawn at once when skipped draws are caught up
_DRAW_CHUNK = 1 << 20


@dataclass
class _Snapshot:
    step: int
    key: int
    stamp: list[np.ndarray]
    via: list[np.ndarray]
    ok: list[np.ndarray]
    ring_stamp: list[np.ndarray]  # live stamps only (see _live_stamps)
    counts: np.ndarray
    relayed_steps: np.ndarray


def _live_stamps(channel: Channel, gi: int) -> np.ndarray:
    """The group's ring stamps with the packets that can never be taken set to -1.

    A packet older than the sample its receiver already holds is never taken (a receiver's
    stamps never decrease), so it changes nothing but its own slot of the ring.
    """
    g = channel._groups[gi]
    held = channel._stamp[gi][channel._R]                 # (n_links, nt)
    return np.where(g.ring_stamp < held[None], -1, g.ring_stamp)


def _shift(array: np.ndarray, steps: int, *, keep_negative: bool) -> np.ndarray:
    """Stamps ``steps`` later: turn the ring by ``steps`` slots, add ``steps``."""
    turned = np.roll(array, steps, axis=0)
    if keep_negative:
        return np.where(turned >= 0, turned + steps, turned)
    return turned + steps


class SteadyPath:
    """The fast path of one :class:`~cosim_formation.blocks.channel.Channel`.

    Parameters
    ----------
    channel : Channel
        The channel (no loss on any link, every link sending every step).

    Attributes
    ----------
    active : bool
        True while on the fast path (the channel's arrays then hold the state of step
        ``entered``).

    """

    def __init__(self, channel: Channel) -> None:
        self.ch = channel
        self.entries = 0  # times the fast path was taken (for tests and benchmarks)
        nt = len(channel._tracked)
        # per group: (nt, 2H, size) samples of each tracked origin, written twice (rows
        # k % H and k % H + H) so that a window of H rows never wraps
        self.length = [4 * g.length + 4 for g in channel._groups]
        self.hist = [np.zeros((nt, 2 * n, g.size)) for n, g in
                     zip(self.length, channel._groups, strict=True)]
        self.pairs = [h.reshape(nt, 2, n, h.shape[2]) for h, n in
                      zip(self.hist, self.length, strict=True)]
        self.flat = [h.reshape(nt * 2 * n, h.shape[2]) for h, n in
                     zip(self.hist, self.length, strict=True)]
        self.reset()

    def reset(self) -> None:
        """Leave the fast path and forget the snapshot (a new run, a restored state)."""
        self.active = False
        self.snapshot: _Snapshot | None = None
        self.entered = 0
        self.step = 0
        self.valid_from: int | None = None  # first step kept in the history rings

    # --- samples of the tracked origins ------------------------------------------------
    def record(self, k: int) -> None:
        """Keep the tracked origins' own samples of step ``k`` (after the exact send)."""
        ch = self.ch
        if self.valid_from is None:
            self.valid_from = k
        for gi, pairs in enumerate(self.pairs):
            m = k % self.length[gi]
            held = ch._held[gi]
            for node, o, _ in ch._own_in:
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
        for n, rows, flat, values in self.taps:
            np.take(flat, rows[k % n], axis=0, out=values, mode="clip")

    # --- entering -----------------------------------------------------------------------
    def watch(self, k: int, key: int) -> None:
        """After the exact update of step ``k``: enter the fast path when steady.

        ``key`` is the link-state interval of t_{k+1}.
        """
        ch = self.ch
        snap = self.snapshot
        state_step = k + 1
        if snap is not None and snap.step == k and snap.key == key and self._shifted(snap):
            end = self._interval_end(state_step, key)
            if end > state_step + 1 and self._fits(state_step) and self._taps_live():
                self._enter(state_step, end, snap)
                self.snapshot = None
                return
        if state_step % CHECK_EVERY == 0:
            self.snapshot = _Snapshot(
                step=state_step, key=key,
                stamp=[s.copy() for s in ch._stamp], via=[v.copy() for v in ch._via],
                ok=[g.ok.copy() for g in ch._groups],
                ring_stamp=[_live_stamps(ch, gi) for gi in range(len(ch._groups))],
                counts=ch.counts.copy(), relayed_steps=ch.relayed_steps.copy())

    def _shifted(self, snap: _Snapshot) -> bool:
        ch = self.ch
        for gi, g in enumerate(ch._groups):
            via = ch._via[gi]
            if not np.array_equal(via, snap.via[gi]):
                return False
            if not np.array_equal(ch._stamp[gi], snap.stamp[gi] + (via >= 0)):
                return False
            if not np.array_equal(g.ok, np.roll(snap.ok[gi], 1, axis=0)):
                return False
            if not np.array_equal(_live_stamps(ch, gi), _shift(snap.ring_stamp[gi], 1,
                                                               keep_negative=True)):
                return False
        return True

    def _interval_end(self, state_step: int, key: int) -> int:
        """First step j > state_step whose time lies in another link-state interval."""
        ch = self.ch
        thresholds = ch._thresholds
        if key >= len(thresholds):
            return 1 << 62
        j = max(state_step + 1, int((thresholds[key] - ch.t0) / ch.h) - 1)
        while bisect.bisect_right(thresholds, ch.t0 + j * ch.h) == key:
            j += 1
        while j - 1 > state_step and bisect.bisect_right(thresholds, ch.t0 + (j - 1) * ch.h) \
                != key:
            j -= 1
        return j

    def _fits(self, state_step: int) -> bool:
        """The samples the state refers to are still in the history ring.

        Those are the held samples, and the samples of the packets sent on the fast path:
        the packets of step ``state_step - 1`` shifted by up to one ring length.
        """
        ch = self.ch
        valid_from = self.valid_from or 0
        for gi, g in enumerate(ch._groups):
            n = self.length[gi]
            live = ch._via[gi] >= 0
            if live.any():
                first = int(ch._stamp[gi][live].min())
                if state_step - first >= n - 1 or first < valid_from:
                    return False
            src = self._last_sent(gi, state_step)[1][live[ch._S]]
            if src.size:
                first = int(src.min())
                if state_step + g.length - first >= n - 1 or first < valid_from:
                    return False
        return True

    def _last_sent(self, gi: int, state_step: int
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The packets each link sent at step ``state_step - 1``.

        Returns ok (n_links,), the sender's stamp (n_links, nt), the stamp carried (-1: none,
        (n_links, nt)) and the value (n_links, nt, size), as views of the rings.
        """
        g = self.ch._groups[gi]
        slots = g.slots[(state_step - 1) % g.length]
        idx = self.ch._link_index
        return (g.ok[slots, idx], g.ring_src[slots, idx], g.ring_stamp[slots, idx],
                g.ring_value[slots, idx])

    def _taps_live(self) -> bool:
        ch = self.ch
        return all(bool((via[ch._tap_r, ch._tap_o] >= 0).all()) for via in ch._via)

    def _enter(self, state_step: int, end: int, snap: _Snapshot) -> None:
        ch = self.ch
        self.active = True
        self.entries += 1
        self.entered = self.step = state_step
        self.end = end
        self.count_step = ch.counts - snap.counts
        self.relayed_step = ch.relayed_steps - snap.relayed_steps
        # per group: the history rows each tap reads at a step k, by k % n
        self.taps = []
        for gi, n in enumerate(self.length):
            stamp = ch._stamp[gi][ch._tap_r, ch._tap_o]        # of step state_step
            offset = (stamp - state_step) % n                 # row of step 0, mod n
            base = (ch._tap_o * 2 * n + offset).astype(np.intp)
            rows = base[None, :] + np.arange(n, dtype=np.intp)[:, None]
            self.taps.append((n, rows, self.flat[gi], ch._out_values[gi]))
        # per group: (both copies of each own origin's rows and columns, input view)
        own_parts = self._own_parts()
        self.own = [(n, [(self.pairs[gi][o][:, :, cols], view) for _, o, parts in own_parts
                         for cols, view in parts[gi]])
                    for gi, n in enumerate(self.length)]

    def _own_parts(self) -> list[tuple[int, int, list[list[tuple[slice, np.ndarray]]]]]:
        """Per own origin: per group, (columns, input view) pairs, merged when adjacent."""
        ch = self.ch
        out = []
        for node, o, views in ch._own_in:
            per_group = []
            for g in ch._groups:
                parts = [(cols, views[j]) for j, cols in zip(g.streams, g.columns,
                                                             strict=True)]
                merged = _adjacent(parts, g.size)
                per_group.append([(slice(0, g.size), merged)] if merged is not None
                                 else parts)
            out.append((node, o, per_group))
        return out

    # --- leaving ------------------------------------------------------------------------
    def leave(self) -> None:
        """Rebuild the exact state of step ``self.step`` and leave the fast path."""
        if not self.active:
            return
        ch = self.ch
        steps = self.step - self.entered
        self.active = False
        if steps == 0:
            return
        for gi, n in enumerate(self.length):
            hist = self.hist[gi]
            via, stamp, held = ch._via[gi], ch._stamp[gi], ch._held[gi]
            live = via >= 0
            self._rebuild_rings(gi, live[ch._S])
            stamp += steps * live
            nodes, origins = np.nonzero(live)
            held[nodes, origins] = hist[origins, stamp[nodes, origins] % n]
        ch.counts += steps * self.count_step
        ch.relayed_steps += steps * self.relayed_step
        draws = steps * len(ch.links)
        while draws > 0:
            chunk = min(draws, _DRAW_CHUNK)
            last = ch.rng.random(chunk)
            draws -= chunk
        if len(ch.links):
            ch._uniform[...] = last[-len(ch.links):]


    def _rebuild_rings(self, gi: int, sender_live: np.ndarray) -> None:
        """The group's rings at step ``self.step``, from those of step ``self.entered``.

        The packets sent on the fast path (steps e .. K-1, at most one ring length of them)
        are those of step e - 1 shifted (a sender's stamp moves on when it holds real data,
        ``sender_live``, shape (n_links, nt)); the older packets stay as they are, except
        that those that arrived (steps e+1 .. K) are no longer in flight.
        """
        ch = self.ch
        g = ch._groups[gi]
        e, K, L, n = self.entered, self.step, g.length, self.length[gi]
        ok, src, ring_stamp, value = self._last_sent(gi, e)
        ok, src, ring_stamp, value = ok.copy(), src.copy(), ring_stamp.copy(), value.copy()
        g.ok[np.arange(e + 1, min(K, e + L) + 1) % L] = False
        sent = np.arange(max(e, K - L), K)                          # (c,)
        delta = (sent - (e - 1))[:, None, None]                     # (c, 1, 1)
        slots = g.slots[sent % L]                                   # (c, n_links)
        idx = ch._link_index[None, :]
        g.ok[slots, idx] = ok[None, :] & (sent[:, None] + g.steps[None, :] > K)
        g.ring_stamp[slots, idx] = np.where(ring_stamp >= 0, ring_stamp + delta, -1)
        new_src = src + delta * sender_live
        g.ring_src[slots, idx] = new_src
        origin = np.arange(len(ch._tracked))[None, None, :]
        g.ring_value[slots, idx] = np.where(sender_live[None, :, :, None],
                                            self.hist[gi][origin, new_src % n], value)


def _adjacent(parts: list[tuple[slice, np.ndarray]], size: int) -> np.ndarray | None:
    """One ``(size,)`` view over the parts when they lie side by side in one buffer."""
    first = parts[0][1]
    root = first
    while isinstance(root.base, np.ndarray):
        root = root.base
    start = first.__array_interface__["data"][0]
    for cols, view in parts:
        inner = view
        while isinstance(inner.base, np.ndarray):
            inner = inner.base
        if inner is not root or not view.flags.c_contiguous or \
                view.__array_interface__["data"][0] != start + 8 * cols.start:
            return None
    offset = start - root.__array_interface__["data"][0]
    if offset + 8 * size > root.nbytes:
        return None
    merged = np.ndarray((size,), dtype=np.float64, buffer=root, offset=offset)
    merged.flags.writeable = False
    return merged
