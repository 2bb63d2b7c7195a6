"""The communication channel between the vehicles: delays, down windows, loss, rate, relay.

Model
-----
Every vehicle is a *node* that holds, for every other vehicle (*origin*), the newest
sample it has of each *stream* (here the origin's ``states`` and ``outputs``) with the
sample's time stamp. A directed link ``sender -> receiver`` carries *packets*: every
``period`` steps (its update rate) the sender transmits the current value of its own
streams and, when relaying is on, the samples it holds of the other origins (never those
of the receiver itself, and only samples it really received). Each stream of a packet
reaches the receiver after that link's delay for the stream.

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
  newer (a tie is broken in favour of the direct link). Before anything arrives it holds
  the origin's initial value, time-stamped t0. So when a follower's direct link from the
  leader goes down, it keeps its last direct sample until the sample relayed through
  another follower is newer; from then on it uses the relayed data, whose age is the sum
  of the delays of both hops (relay policy ``"newest"``). With relay policy ``"none"`` the
  links carry only the sender's own data.

Sending and delivery happen in :meth:`Channel.update` (sending from the inputs at t_k and
the samples held at t_k, then delivering what arrives at t_k + h), so every delay is
exactly D steps and a relayed sample is exactly D1 + D2 steps old. The in-flight packets
live in one ring buffer per link and stream (D slots), preallocated; nothing is allocated
per step.

Inputs: ``{sender}__{stream}`` for each vehicle that sends on a link. Outputs, for each
*tap* (receiver, origin): ``{receiver}__{origin}__{stream}`` (the sample held) and
``{receiver}__{origin}__{stream}_age`` (its age, s).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim_formation.blocks.timefunctions import active
from cosim_formation.master.block import Block, Port

#: relay policies
RELAY_POLICIES = ("newest", "none")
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


class _Lane:
    """The ring buffer of one (link, stream): D slots of in-flight samples."""

    def __init__(self, steps: int, n_origins: int, size: int) -> None:
        self.steps = steps
        self.arrival = np.full(steps, -1, dtype=np.int64)
        self.stamp = np.full((steps, n_origins), -1, dtype=np.int64)
        self.value = np.zeros((steps, n_origins, size))

    def clear(self) -> None:
        self.arrival.fill(-1)
        self.stamp.fill(-1)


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
        (receiver, origin) pairs whose held samples are outputs.
    initial : mapping of str to mapping of str to array_like
        origin -> stream -> the value held before any sample arrives.
    step : float
        The master's base step h, s.
    seed : int
        Seed of the loss generator.
    relay : {"newest", "none"}
        Relay policy (see the module docstring).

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
        senders = [v for v in self.vehicles if any(k.sender == v for k in self.links)]
        inputs = [Port(f"{v}__{s.name}", (s.size,), s.unit) for v in senders for s in self.streams]
        outputs = []
        for r, o in self.taps:
            for s in self.streams:
                outputs += [Port(f"{r}__{o}__{s.name}", (s.size,), s.unit),
                            Port(f"{r}__{o}__{s.name}_age", (), "s")]
        super().__init__(name, inputs=inputs, outputs=outputs)
        self.h = float(step)
        self.seed = int(seed)
        self.relay = relay
        self._index = index
        self._senders = tuple(senders)
        n = len(self.vehicles)
        self._initial = [np.zeros((n, s.size)) for s in self.streams]
        for origin, values in initial.items():
            for j, s in enumerate(self.streams):
                if s.name in values:
                    self._initial[j][index[origin]] = np.asarray(values[s.name], dtype=float)
        self._steps = [[delay_steps(k.delays.get(s.name, 0.0), self.h) for s in self.streams]
                       for k in self.links]
        self._lanes = [[_Lane(d, n, s.size) for d, s in zip(steps, self.streams, strict=True)]
                       for steps in self._steps]
        self._relay_origins = [
            [index[v] for v in self.vehicles if v not in (k.sender, k.receiver)]
            if relay == "newest" else [] for k in self.links]
        self._ends = [(index[k.sender], index[k.receiver]) for k in self.links]
        self._carried = [[index[k.sender], *relayed]
                         for k, relayed in zip(self.links, self._relay_origins, strict=True)]
        self._tap_index = [(index[r], index[o]) for r, o in self.taps]
        self._uniform = np.empty(len(self.links))
        self.initialize(0.0)

    # --- life cycle -------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        """Hold the initial values (stamped t0), empty the rings, reseed, zero the counts."""
        n = len(self.vehicles)
        # per stream: held value (node, origin, size), its stamp and the node it came via
        self.held = [np.broadcast_to(init, (n, *init.shape)).copy() for init in self._initial]
        self.stamp = [np.zeros((n, n), dtype=np.int64) for _ in self.streams]
        self.via = [np.full((n, n), -1, dtype=np.int64) for _ in self.streams]
        for lanes in self._lanes:
            for lane in lanes:
                lane.clear()
        self.rng = np.random.default_rng(self.seed)
        self.counts = np.zeros((len(self.links), len(self.streams), len(COUNTERS)),
                               dtype=np.int64)
        self.relayed_steps = np.zeros((len(self.taps), len(self.streams)), dtype=np.int64)

    def on_bind(self) -> None:
        """Cache the views of the inputs and outputs."""
        self._in = [[self.u[f"{v}__{s.name}"] for s in self.streams] if v in self._senders
                    else None for v in self.vehicles]
        self._out = [[(self._index[r], self._index[o], j, self.y[f"{r}__{o}__{s.name}"],
                       self.y[f"{r}__{o}__{s.name}_age"]) for j, s in enumerate(self.streams)]
                     for r, o in self.taps]

    def _step_of(self, t: float) -> int:
        return round((t - self.t0) / self.h)

    def output(self, t: float) -> None:
        """Write the held samples of every tap and their ages at ``t``."""
        k = self._step_of(t)
        h = self.h
        for tap in self._out:
            for r, o, j, value, age in tap:
                value[...] = self.held[j][r, o]
                age[...] = (k - self.stamp[j][r, o]) * h

    def update(self, t: float, h: float) -> None:
        """Send the packets of step k, then deliver those that arrive at step k + 1."""
        k = self._step_of(t)
        for i, (r, o) in enumerate(self._tap_index):
            for j, via in enumerate(self.via):
                if via[r, o] >= 0 and via[r, o] != o:
                    self.relayed_steps[i, j] += 1
        if any(k % link.period == 0 for link in self.links):
            self.rng.random(out=self._uniform)
        for i, link in enumerate(self.links):
            self._send(i, link, k)
        t_next = self.t0 + (k + 1) * self.h
        for i, link in enumerate(self.links):
            self._deliver(i, link, k + 1, link.is_down(t_next))

    def _send(self, i: int, link: Link, k: int) -> None:
        lanes = self._lanes[i]
        for lane in lanes:
            slot = k % lane.steps
            lane.arrival[slot] = -1
            lane.stamp[slot].fill(-1)
        if k % link.period:
            return
        counts = self.counts[i]
        counts[:, 0] += 1
        if link.is_down(self.t0 + k * self.h):
            counts[:, 3] += 1
            return
        if self._uniform[i] < link.loss:
            counts[:, 2] += 1
            return
        s, _ = self._ends[i]
        own = self._in[s]
        for j, lane in enumerate(lanes):
            slot = k % lane.steps
            lane.arrival[slot] = k + lane.steps
            lane.stamp[slot, s] = k
            lane.value[slot, s] = own[j]
            for o in self._relay_origins[i]:
                if self.via[j][s, o] >= 0:
                    lane.stamp[slot, o] = self.stamp[j][s, o]
                    lane.value[slot, o] = self.held[j][s, o]

    def _deliver(self, i: int, link: Link, k: int, down: bool) -> None:
        s, r = self._ends[i]
        counts = self.counts[i]
        for j, lane in enumerate(self._lanes[i]):
            slot = k % lane.steps
            if lane.arrival[slot] != k:
                continue
            lane.arrival[slot] = -1
            if down:
                counts[j, 3] += 1
                continue
            counts[j, 1] += 1
            stamps, held, stamp, via = lane.stamp[slot], self.held[j], self.stamp[j], self.via[j]
            for o in self._carried[i]:
                new = stamps[o]
                if new < 0:
                    continue
                if new > stamp[r, o] or (new == stamp[r, o] and o == s and via[r, o] != s):
                    stamp[r, o] = new
                    held[r, o] = lane.value[slot, o]
                    via[r, o] = s
                    if o != s:
                        counts[j, 4] += 1

    # --- state ------------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Return a deep copy of the held samples, rings, generator and counters."""
        return copy.deepcopy({
            "held": self.held, "stamp": self.stamp, "via": self.via,
            "lanes": [[(ln.arrival, ln.stamp, ln.value) for ln in lanes]
                      for lanes in self._lanes],
            "rng": self.rng.bit_generator.state, "counts": self.counts,
            "relayed_steps": self.relayed_steps,
        })

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a snapshot from :meth:`get_state`."""
        state = copy.deepcopy(state)
        self.held, self.stamp, self.via = state["held"], state["stamp"], state["via"]
        for lanes, saved in zip(self._lanes, state["lanes"], strict=True):
            for lane, (arrival, stamp, value) in zip(lanes, saved, strict=True):
                lane.arrival[...], lane.stamp[...], lane.value[...] = arrival, stamp, value
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]
        self.counts, self.relayed_steps = state["counts"], state["relayed_steps"]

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
