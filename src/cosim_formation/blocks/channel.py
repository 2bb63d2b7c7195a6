"""The communication channel between the vehicles: delays, down windows, loss, rate, relay.

Model
-----
Every vehicle is a *node* that holds, for every *tracked origin* (a vehicle whose data
some receiver taps, here the leader), the newest sample it has of each *stream* (here the
origin's ``states`` and ``outputs``) with the sample's time stamp. A directed link
``sender -> receiver`` carries *packets*: every ``period`` steps (its update rate) the
sender transmits the current value of its own streams and, when relaying is on, the
samples it holds of the tracked origins (never those of the receiver itself, and only
samples it really received). Each stream of a packet reaches the receiver after that
link's delay for the stream.

- **Delays.** A stream's delay is counted in whole base steps:
  ``D = max(1, ceil(delay / h))`` (a delay that is a whole number of steps within 1e-9 is
  taken as that number). A delay that is a whole number of steps is exact; any other is
  rounded *up* to the next communication point (the receiver is a sampled system and
  first sees the sample there); no interpolation. D >= 1, so the channel has no direct
  feedthrough and breaks every loop like a unit delay.
- **Down windows** ``[start, end)``: a packet sent while its link is down is dropped, and
  so is a stream whose arrival falls in a down window.
- **Loss.** Each transmission is lost with the link's probability (one uniform number per
  link and send instant, from a seeded :class:`numpy.random.Generator` that is part of
  the block's state); a lost transmission loses all its streams.
- **Newest sample.** A receiver replaces its sample of an origin when the arriving one is
  newer (a tie is broken in favour of the direct link; packets arriving at the same step
  are taken in the order of the links). Before anything arrives it holds the origin's
  initial value, time-stamped t0.

Relay policies:

- ``"newest"``: every node forwards the samples it holds on all its links (flooding). When
  a follower's direct link from the leader goes down, it keeps its last direct sample until
  the sample relayed through another follower is newer; from then on it uses the relayed
  data, whose age is the sum of the delays of both hops.
- ``"shortest"``: routing. For each stream and tracked origin, the path of least total
  delay over the links that are up is found (Dijkstra, ties to the direct link) each
  time a link goes down or comes back up, not at every step; a node
  forwards an origin's samples only to the nodes it is the next hop for, and a receiver
  takes them only from its next hop back towards the origin (and only when newer).
- ``"none"``: the links carry only the sender's own data.

Sending and delivery happen in :meth:`Channel.update` (sending from the inputs at t_k and
the samples held at t_k, then delivering what arrives at t_k + h), so every delay is
exactly D steps and a relayed sample is exactly D1 + D2 steps old. Streams with the same
delay on every link travel together. The in-flight packets of all links live in one ring
buffer per group of streams, indexed by arrival step (D_max + 1 slots), preallocated; the
work of a step is a fixed number of numpy operations over all links, with no allocation
that grows with time. Packets that reach the same receiver at the same step are taken in
rounds (round q: the q-th incoming link of every receiver), so the result is that of
taking them one by one in link order.

Inputs: ``{sender}__{stream}`` for each vehicle that sends on a link. Outputs, for each
*tap* (receiver, origin): ``{receiver}__{origin}__{stream}`` (the sample held) and
``{receiver}__{origin}__{stream}_age`` (its age, s).
"""

from __future__ import annotations

import bisect
import copy
import heapq
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim_formation.blocks.channel_steady import SteadyPath
from cosim_formation.blocks.timefunctions import TIME_EPS, active
from cosim_formation.errors import DiagramError
from cosim_formation.master.block import Block, Port, stack_views

#: relay policies
RELAY_POLICIES = ("newest", "shortest", "none")
#: counters kept per link and stream
COUNTERS = ("sent", "delivered", "lost", "down", "relayed")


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

    def is_down(self, t: float) -> bool:
        """Tell whether the link is down at time ``t`` (s)."""
        return any(active(t, a) and not active(t, b) for a, b in self.down)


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


class _Group:
    """Streams with the same delay on every link, and the in-flight packets they share.

    Attributes
    ----------
    streams : list of int
        Indices of the streams of the group.
    columns : list of slice
        Each stream's columns in the group's values.
    steps : ndarray, shape (n_links,)
        Delay of each link, base steps.
    slots : ndarray, shape (L, n_links)
        Ring slot of a packet sent at a step k with k % L = m: ``slots[m]``.

    """

    def __init__(self, streams: list[int], sizes: list[int], steps: np.ndarray,
                 n_links: int, n_tracked: int) -> None:
        self.streams = streams
        offsets = np.cumsum([0, *sizes])
        self.columns = [slice(int(a), int(b)) for a, b in itertools.pairwise(offsets)]
        self.size = int(offsets[-1])
        self.steps = steps
        length = int(steps.max()) + 1 if n_links else 1
        self.length = length
        self.slots = (np.arange(length)[:, None] + steps[None, :]) % length
        self.ok = np.zeros((length, n_links), dtype=bool)
        self.ring_stamp = np.full((length, n_links, n_tracked), -1, dtype=np.int64)
        self.ring_value = np.zeros((length, n_links, n_tracked, self.size))
        # the sender's stamp of every value in flight (carried or not): the steady path
        # rebuilds ring_value from it
        self.ring_src = np.full((length, n_links, n_tracked), -1, dtype=np.int64)

    def clear(self) -> None:
        self.ok.fill(False)
        self.ring_stamp.fill(-1)
        self.ring_src.fill(-1)


class Channel(Block):
    """All the links of a formation, as one block.

    Parameters
    ----------
    name : str
        Block name.
    vehicles : sequence of str
        Every node, in order.
    streams : sequence of Stream
        What each sender sends (an input ``{vehicle}__{stream}`` per sender and stream).
    links : sequence of Link
        The directed links.
    taps : sequence of (str, str)
        (receiver, origin) pairs whose held samples are outputs (receiver != origin).
    initial : mapping of str to mapping of str to array_like
        origin -> stream -> the value held before any sample arrives.
    step : float
        The master's base step h, s.
    seed : int
        Seed of the loss generator.
    relay : {"newest", "shortest", "none"}
        Relay policy (see the module docstring).
    steady : bool
        Take the steady-state fast path (:mod:`cosim_formation.blocks.channel_steady`)
        when no link loses packets and every link sends at every step; the results are
        the same bit for bit.

    """

    def __init__(
        self,
        name: str,
        *,
        vehicles: Sequence[str],
        streams: Sequence[Stream],
        links: Sequence[Link],
        taps: Sequence[tuple[str, str]],
        initial: Mapping[str, Mapping[str, Any]],
        step: float,
        seed: int = 0,
        relay: str = "newest",
        steady: bool = True,
    ) -> None:
        self.vehicles = tuple(vehicles)
        self.streams = tuple(streams)
        self.links = tuple(links)
        self.taps = tuple((str(r), str(o)) for r, o in taps)
        if relay not in RELAY_POLICIES:
            raise ValueError(f"block {name!r}: relay policy {relay!r}; allowed {RELAY_POLICIES}")
        index = {v: i for i, v in enumerate(self.vehicles)}
        for link in self.links:
            for end in (link.sender, link.receiver):
                if end not in index:
                    raise ValueError(f"block {name!r}: link {link.label} names unknown "
                                     f"vehicle {end!r} (vehicles: {list(self.vehicles)})")
        for r, o in self.taps:
            if r not in index or o not in index or r == o:
                raise ValueError(f"block {name!r}: tap ({r!r}, {o!r}) must name two different "
                                 f"vehicles (vehicles: {list(self.vehicles)})")
        senders = [v for v in self.vehicles if any(k.sender == v for k in self.links)]
        self.h = float(step)
        self._steps = [[delay_steps(k.delays.get(s.name, 0.0), self.h) for s in self.streams]
                       for k in self.links]
        self._groups_of_streams = self._stream_groups()
        inputs = [Port(f"{v}__{s.name}", (s.size,), s.unit) for v in senders for s in self.streams]
        outputs = []
        for members in self._groups_of_streams:
            outputs += [Port(f"{r}__{o}__{self.streams[j].name}", (self.streams[j].size,),
                             self.streams[j].unit) for r, o in self.taps for j in members]
            outputs += [Port(f"{r}__{o}__{self.streams[j].name}_age", (), "s")
                        for r, o in self.taps for j in members]
        super().__init__(name, inputs=inputs, outputs=outputs)
        self.seed = int(seed)
        self.relay = relay
        self._index = index
        self._senders = tuple(senders)
        self._setup_arrays(index, initial)
        fast = steady and bool(self.taps) and self._every_step and not self._loss.any()
        self._steady = SteadyPath(self) if fast else None
        self.initialize(0.0)

    # --- construction -----------------------------------------------------------------
    def _stream_groups(self) -> list[list[int]]:
        groups: dict[tuple[int, ...], list[int]] = {}
        for j in range(len(self.streams)):
            groups.setdefault(tuple(row[j] for row in self._steps), []).append(j)
        return list(groups.values())

    def _setup_arrays(self, index: dict[str, int], initial: Mapping[str, Mapping[str, Any]]
                      ) -> None:
        links = self.links
        tracked = sorted({index[o] for _, o in self.taps})
        self._tracked = np.asarray(tracked, dtype=np.int64)
        self._tpos = {node: i for i, node in enumerate(tracked)}
        nt = len(tracked)
        self._S = np.asarray([index[k.sender] for k in links], dtype=np.intp)
        self._R = np.asarray([index[k.receiver] for k in links], dtype=np.intp)
        self._periods = np.asarray([k.period for k in links], dtype=np.int64)
        self._every_step = bool(np.all(self._periods == 1))
        self._loss = np.asarray([k.loss for k in links], dtype=float)
        origin = self._tracked[None, :]
        self._direct = origin == self._S[:, None]                      # (n_links, nt)
        carry = origin != self._R[:, None]
        if self.relay == "none":
            carry &= self._direct
        self._carry = carry
        self._groups = []
        for members in self._groups_of_streams:
            steps = np.asarray([self._steps[i][members[0]] for i in range(len(links))],
                               dtype=np.int64)
            self._groups.append(_Group(members, [self.streams[j].size for j in members],
                                       steps, len(links), nt))
        self._initial = []
        for g in self._groups:
            init = np.zeros((nt, g.size))
            for o, node in enumerate(tracked):
                values = initial.get(self.vehicles[node], {})
                for j, cols in zip(g.streams, g.columns, strict=True):
                    if self.streams[j].name in values:
                        init[o, cols] = np.asarray(values[self.streams[j].name], dtype=float)
            self._initial.append(init)
        # packets reaching one receiver at one step are taken in rounds, in link order
        incoming: dict[int, int] = {}
        rounds: list[list[int]] = []
        for i, r in enumerate(self._R.tolist()):
            q = incoming.get(r, 0)
            incoming[r] = q + 1
            if q == len(rounds):
                rounds.append([])
            rounds[q].append(i)
        self._rounds = [np.asarray(q, dtype=np.intp) for q in rounds]
        self._own = [(index[v], self._tpos[index[v]]) for v in self._senders
                     if index[v] in self._tpos]
        self._tap_r = np.asarray([index[r] for r, _ in self.taps], dtype=np.intp)
        self._tap_o = np.asarray([self._tpos[index[o]] for _, o in self.taps], dtype=np.intp)
        self._tap_origin = np.asarray([index[o] for _, o in self.taps], dtype=np.int64)
        windows = [(i, a, b) for i, k in enumerate(links) for a, b in k.down]
        self._w_link = np.asarray([w[0] for w in windows], dtype=np.intp)
        self._w_start = np.asarray([w[1] for w in windows], dtype=float)
        self._w_end = np.asarray([w[2] for w in windows], dtype=float)
        self._thresholds = sorted({x - TIME_EPS for _, a, b in windows for x in (a, b)
                                   if math.isfinite(x)})
        self._uniform = np.empty(len(links))
        self._link_index = np.arange(len(links))

    # --- life cycle -------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        """Hold the initial values (stamped t0), empty the rings, reseed, zero the counts."""
        n, nt = len(self.vehicles), len(self._tracked)
        # per group: held value (node, tracked origin, size), its stamp and the node it came via
        self._held = [np.broadcast_to(init, (n, *init.shape)).copy() for init in self._initial]
        self._stamp = [np.zeros((n, nt), dtype=np.int64) for _ in self._groups]
        self._via = [np.full((n, nt), -1, dtype=np.int64) for _ in self._groups]
        for g in self._groups:
            g.clear()
        self.rng = np.random.default_rng(self.seed)
        self.counts = np.zeros((len(self.links), len(self.streams), len(COUNTERS)),
                               dtype=np.int64)
        self.relayed_steps = np.zeros((len(self.taps), len(self.streams)), dtype=np.int64)
        self._down_cache: dict[int, np.ndarray] = {}
        self._route_key: int | None = None
        self._next_hop = [np.full((n, nt), -1, dtype=np.int64) for _ in self._groups]
        self._accept_from = [np.full((n, nt), -1, dtype=np.int64) for _ in self._groups]
        if self._steady is not None:
            self._steady.reset()

    def _settle(self) -> None:
        """Bring the arrays up to date when on the steady fast path."""
        if self._steady is not None:
            self._steady.leave()

    @property
    def held(self) -> list[np.ndarray]:
        """Per stream: the held samples, shape (n_vehicles, n_tracked_origins, size)."""
        self._settle()
        out: list[np.ndarray] = [np.empty(0)] * len(self.streams)
        for g, held in zip(self._groups, self._held, strict=True):
            for j, cols in zip(g.streams, g.columns, strict=True):
                out[j] = held[:, :, cols]
        return out

    def on_bind(self) -> None:
        """Cache the views of the inputs and outputs (one array per group and kind)."""
        self._own_in = []
        for node, o in self._own:
            v = self.vehicles[node]
            self._own_in.append((node, o, [self.u[f"{v}__{self.streams[j].name}"]
                                           for j in range(len(self.streams))]))
        self._out_values, self._out_ages = [], []
        for g in self._groups:
            names = [f"{r}__{o}__{self.streams[j].name}" for r, o in self.taps for j in g.streams]
            first = names[::len(g.streams)]
            values = stack_views([self.y[n] for n in first], width=g.size)
            ages = stack_views([self.y[n + "_age"] for n in first], width=len(g.streams))
            if names and (values is None or ages is None):  # pragma: no cover - layout
                raise DiagramError(f"block {self.name!r}: the outputs are not laid out "
                                   "side by side in declaration order")
            self._out_values.append(values)
            self._out_ages.append(ages)

    def _step_of(self, t: float) -> int:
        return round((t - self.t0) / self.h)

    def output(self, t: float) -> None:
        """Write the held samples of every tap and their ages at ``t``."""
        if not self.taps:
            return
        k = self._step_of(t)
        steady = self._steady
        if steady is not None and steady.active:
            steady.output(k)
            return
        h = self.h
        r, o = self._tap_r, self._tap_o
        for held, stamp, values, ages in zip(self._held, self._stamp, self._out_values,
                                             self._out_ages, strict=True):
            values[...] = held[r, o]
            ages[...] = ((k - stamp[r, o]) * h)[:, None]

    # --- link states and routes ---------------------------------------------------------
    def _down(self, t: float) -> np.ndarray:
        """Which links are down at ``t`` (s); computed once per interval between switches."""
        key = bisect.bisect_right(self._thresholds, t)
        mask = self._down_cache.get(key)
        if mask is None:
            mask = np.zeros(len(self.links), dtype=bool)
            on = (t >= self._w_start - TIME_EPS) & ~(t >= self._w_end - TIME_EPS)
            mask[self._w_link[on]] = True
            self._down_cache[key] = mask
        return mask

    def _route(self, t: float) -> None:
        """Recompute the least-delay routes when the set of up links changed."""
        key = bisect.bisect_right(self._thresholds, t)
        if key == self._route_key:
            return
        self._route_key = key
        up = ~self._down(t)
        for gi, g in enumerate(self._groups):
            accept = self._accept_from[gi]
            hop = self._next_hop[gi]
            accept.fill(-1)
            for o, origin in enumerate(self._tracked.tolist()):
                accept[:, o] = _least_delay_predecessors(
                    len(self.vehicles), origin, self._S[up], self._R[up], g.steps[up])
            # s forwards o to r when s is r's predecessor; hop[s, o] is unused but kept
            hop[...] = accept

    # --- stepping -----------------------------------------------------------------------
    def update(self, t: float, h: float) -> None:
        """Send the packets of step k, then deliver those that arrive at step k + 1."""
        k = self._step_of(t)
        steady = self._steady
        if steady is not None and steady.active:
            if k == steady.step and k + 1 < steady.end:
                steady.push(k)
                return
            steady.leave()
        t_now = self.t0 + k * self.h
        self._count_relayed_steps()
        links = len(self.links)
        sending = (np.ones(links, dtype=bool) if self._every_step
                   else (k % self._periods) == 0)
        if self._every_step or sending.any():
            self.rng.random(out=self._uniform)
        down = self._down(t_now)
        counts = self.counts
        counts[:, :, 0] += sending[:, None]
        blocked = sending & down
        counts[:, :, 3] += blocked[:, None]
        lost = sending & ~down & (self._uniform < self._loss)
        counts[:, :, 2] += lost[:, None]
        ok = sending & ~down & ~lost
        shortest = self.relay == "shortest"
        if shortest:
            self._route(t_now)
        for gi, g in enumerate(self._groups):
            self._send(gi, g, k, ok, shortest)
        down_next = self._down(self.t0 + (k + 1) * self.h)
        for gi, g in enumerate(self._groups):
            self._deliver(gi, g, k + 1, down_next, shortest)
        if steady is not None:
            steady.record(k)
            steady.watch(k, bisect.bisect_right(self._thresholds, self.t0 + (k + 1) * self.h))

    def _count_relayed_steps(self) -> None:
        r, o, origin = self._tap_r, self._tap_o, self._tap_origin
        for g, via in zip(self._groups, self._via, strict=True):
            v = via[r, o]
            relayed = (v >= 0) & (v != origin)
            self.relayed_steps[:, g.streams] += relayed[:, None]

    def _send(self, gi: int, g: _Group, k: int, ok: np.ndarray, shortest: bool) -> None:
        held, stamp, via = self._held[gi], self._stamp[gi], self._via[gi]
        for node, o, views in self._own_in:
            for j, cols in zip(g.streams, g.columns, strict=True):
                held[node, o, cols] = views[j]
            stamp[node, o] = k
            via[node, o] = node
        S = self._S
        slots = g.slots[k % g.length]
        idx = self._link_index
        g.ok[slots, idx] = ok
        carry = self._carry & (via[S] >= 0) & ok[:, None]
        if shortest:
            carry &= self._accept_from[gi][self._R] == S[:, None]
        sent = stamp[S]
        g.ring_stamp[slots, idx] = np.where(carry, sent, -1)
        g.ring_src[slots, idx] = sent
        g.ring_value[slots, idx] = held[S]

    def _deliver(self, gi: int, g: _Group, k: int, down: np.ndarray, shortest: bool) -> None:
        m = k % g.length
        arrived = g.ok[m]
        if not arrived.any():
            return
        counts = self.counts
        streams = g.streams
        counts[:, streams, 3] += (arrived & down)[:, None]
        delivered = arrived & ~down
        counts[:, streams, 1] += delivered[:, None]
        arrived[...] = False
        held, stamp, via = self._held[gi], self._stamp[gi], self._via[gi]
        ring_stamp, ring_value = g.ring_stamp[m], g.ring_value[m]
        for q in self._rounds:
            new = ring_stamp[q]
            valid = delivered[q][:, None] & (new >= 0)
            if not valid.any():
                continue
            r, s = self._R[q], self._S[q]
            cur, came = stamp[r], via[r]
            direct = self._direct[q]
            take = valid & ((new > cur) | ((new == cur) & direct & (came != s[:, None])))
            if shortest:
                take &= self._accept_from[gi][r] == s[:, None]
            rows, origins = np.nonzero(take)
            if rows.size == 0:
                continue
            receivers = r[rows]
            stamp[receivers, origins] = new[rows, origins]
            held[receivers, origins] = ring_value[q[rows], origins]
            via[receivers, origins] = s[rows]
            relayed = ~direct[rows, origins]
            if relayed.any():
                np.add.at(counts, (q[rows[relayed]], streams[0], 4), 1)
                for j in streams[1:]:
                    np.add.at(counts, (q[rows[relayed]], j, 4), 1)

    # --- state ------------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Return a deep copy of the held samples, rings, generator and counters."""
        self._settle()
        return copy.deepcopy({
            "held": self._held, "stamp": self._stamp, "via": self._via,
            "rings": [(g.ok, g.ring_stamp, g.ring_value, g.ring_src) for g in self._groups],
            "rng": self.rng.bit_generator.state, "counts": self.counts,
            "relayed_steps": self.relayed_steps, "route_key": self._route_key,
            "accept_from": self._accept_from,
        })

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a snapshot from :meth:`get_state`."""
        state = copy.deepcopy(state)
        self._held, self._stamp, self._via = state["held"], state["stamp"], state["via"]
        for g, (ok, ring_stamp, ring_value, ring_src) in zip(self._groups, state["rings"],
                                                             strict=True):
            g.ok[...], g.ring_stamp[...], g.ring_value[...] = ok, ring_stamp, ring_value
            g.ring_src[...] = ring_src
        if self._steady is not None:
            self._steady.reset()
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]
        self.counts, self.relayed_steps = state["counts"], state["relayed_steps"]
        self._route_key, self._accept_from = state["route_key"], state["accept_from"]

    # --- statistics -------------------------------------------------------------------
    def statistics(self) -> dict[str, Any]:
        """Counters of the run so far.

        Returns
        -------
        dict
            ``links``: ``"sender->receiver"`` -> stream -> {sent, delivered, lost, down,
            relayed} (``relayed``: samples of other origins delivered that became the
            receiver's newest); ``receivers``: ``"receiver<-origin"`` -> stream ->
            {relayed_steps} (steps at which the held sample had come through a relay).

        """
        self._settle()
        links = {}
        for i, link in enumerate(self.links):
            links[link.label] = {
                s.name: {c: int(self.counts[i, j, n]) for n, c in enumerate(COUNTERS)}
                for j, s in enumerate(self.streams)}
        receivers = {
            f"{r}<-{o}": {s.name: {"relayed_steps": int(self.relayed_steps[i, j])}
                          for j, s in enumerate(self.streams)}
            for i, (r, o) in enumerate(self.taps)}
        return {"links": links, "receivers": receivers,
                "delay_steps": {link.label: dict(zip([s.name for s in self.streams],
                                                     self._steps[i], strict=True))
                                for i, link in enumerate(self.links)}}


def _least_delay_predecessors(n: int, origin: int, senders: np.ndarray,
                              receivers: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Dijkstra from ``origin``: each node's previous hop on a least-delay path.

    Parameters
    ----------
    n : int
        Number of nodes.
    origin : int
        The source node.
    senders, receivers, steps : ndarray, shape (n_links,)
        The links that are up and their delays (base steps, >= 1).

    Returns
    -------
    ndarray, shape (n,)
        The predecessor of each node (-1 for the origin and for nodes it cannot reach).
        Ties go to the direct link from the origin, then to the relay found first.

    """
    out: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for s, r, d in zip(senders.tolist(), receivers.tolist(), steps.tolist(), strict=True):
        out[s].append((r, d))
    dist = [math.inf] * n
    pred = [-1] * n
    dist[origin] = 0
    heap = [(0, origin)]
    done = [False] * n
    while heap:
        d_u, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        for v, d in out[u]:
            nd = d_u + d
            if v != origin and (nd < dist[v] or (nd == dist[v] and u == origin
                                                 and pred[v] != origin)):
                dist[v] = nd
                pred[v] = u
                heapq.heappush(heap, (nd, v))
    return np.asarray(pred, dtype=np.int64)
