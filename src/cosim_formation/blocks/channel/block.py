"""The channel block: all the links of a formation, delays, down windows, loss, rate, relay.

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

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cosim_formation.blocks.channel import kernel
from cosim_formation.blocks.channel.exact import ExactStepper
from cosim_formation.blocks.channel.layout import ChannelLayout, channel_layout
from cosim_formation.blocks.channel.links import Link, Stream
from cosim_formation.blocks.channel.ports import PortViews, port_views
from cosim_formation.blocks.channel.spec import ChannelTopology, channel_spec, start_values
from cosim_formation.blocks.channel.state import COUNTERS, ChannelState
from cosim_formation.loop.kernels import CoreHandle
from cosim_formation.master.block import Block, Port
from cosim_formation.master.forms import CoreForm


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

    Attributes
    ----------
    layout : ChannelLayout
        The fixed structure (indices, groups of streams, link schedule).
    state : ChannelState
        The run-time state (while the compiled loop runs the core, the core holds it).

    Raises
    ------
    BlockParameterError
        An unknown relay policy, a link or tap naming an unknown vehicle.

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
        layout = channel_layout(name, vehicles=vehicles, streams=streams, links=links,
                                taps=taps, initial=initial, step=step, relay=relay)
        self.layout: ChannelLayout = layout
        self.vehicles, self.streams, self.links = layout.vehicles, layout.streams, layout.links
        self.taps, self.relay, self.h = layout.taps, layout.relay, layout.h
        self.seed = int(seed)
        super().__init__(name, inputs=[Port(f"{v}__{s.name}", (s.size,), s.unit)
                                       for v in layout.senders for s in layout.streams],
                         outputs=_outputs(layout))
        self._exact = ExactStepper(layout)
        self._ports: PortViews | None = None
        self.initialize(0.0)

    # --- life cycle -------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        """Hold the initial values (stamped t0), empty the rings, reseed, zero the counts."""
        self.state = ChannelState.initial(self.layout, seed=self.seed)

    def on_bind(self) -> None:
        """Cache the views of the inputs and outputs (one array per group and kind)."""
        self._ports = port_views(self.name, self.layout, self.u, self.y)

    def core_form(self, *, step: float) -> CoreForm | None:
        """The channel's core with this channel's topology and values (None: no taps)."""
        if not self.taps or self.period != 1:
            return None
        topology, values = from_channel(self)
        def prepare(core: CoreHandle) -> None:
            self.state = kernel.prepare(core, self.layout, self.state)

        def finish(core: CoreHandle) -> None:
            self.state = kernel.state_of(core, self.layout, self.state, t0=self.t0)

        return CoreForm(channel_spec(topology), values, prepare=prepare, finish=finish)

    def details(self) -> dict[str, Any]:
        """The seed of the loss generator."""
        return {"seed": self.seed}

    @property
    def held(self) -> list[np.ndarray]:
        """Per stream: the held samples, shape (n_vehicles, n_tracked_origins, size)."""
        state = self.state
        out: list[np.ndarray] = [np.empty(0)] * len(self.streams)
        for g, held in zip(self.layout.groups, state.held, strict=True):
            for j, cols in zip(g.streams, g.columns, strict=True):
                out[j] = held[:, :, cols]
        return out

    def _step_of(self, t: float) -> int:
        return round((t - self.t0) / self.h)

    def _bound(self) -> PortViews:
        if self._ports is None:  # pragma: no cover - the master binds before stepping
            raise RuntimeError(f"block {self.name!r} is not bound to a master")
        return self._ports

    def output(self, t: float) -> None:
        """Write the held samples of every tap and their ages at ``t``."""
        if self.taps:
            self._exact.output(self.state, self._bound(), self._step_of(t))

    def update(self, t: float, h: float) -> None:
        """Send the packets of step k, then deliver those that arrive at step k + 1."""
        self._exact.update(self.state, self._bound(), self._step_of(t), t0=self.t0)

    # --- state ------------------------------------------------------------------------
    def get_state(self) -> ChannelState:
        """Return an independent copy of the state (held samples, rings, generator, counts)."""
        return self.state.copy()

    def set_state(self, state: ChannelState) -> None:
        """Restore a snapshot from :meth:`get_state`."""
        self.state = state.copy()

    # --- statistics -------------------------------------------------------------------
    def statistics(self) -> dict[str, Any]:
        """Counters of the run so far.

        Returns
        -------
        dict
            ``links``: ``"sender->receiver"`` -> stream -> {sent, delivered, lost, down,
            relayed} (``relayed``: samples of other origins delivered that became the
            receiver's newest); ``receivers``: ``"receiver<-origin"`` -> stream ->
            {relayed_steps} (steps at which the held sample had come through a relay);
            ``delay_steps``: ``"sender->receiver"`` -> stream -> delay in base steps.

        """
        state = self.state
        names = [s.name for s in self.streams]
        links = {
            link.label: {s: {c: int(state.counts[i, j, n]) for n, c in enumerate(COUNTERS)}
                         for j, s in enumerate(names)}
            for i, link in enumerate(self.links)}
        receivers = {
            f"{r}<-{o}": {s: {"relayed_steps": int(state.relayed_steps[i, j])}
                          for j, s in enumerate(names)}
            for i, (r, o) in enumerate(self.taps)}
        return {"links": links, "receivers": receivers,
                "delay_steps": {link.label: dict(zip(names, self.layout.delay_steps[i],
                                                     strict=True))
                                for i, link in enumerate(self.links)}}


def _outputs(layout: ChannelLayout) -> list[Port]:
    """Per group: the taps' samples, then their ages (the order the views rely on)."""
    streams, taps = layout.streams, layout.taps
    outputs = []
    for g in layout.groups:
        outputs += [Port(f"{r}__{o}__{streams[j].name}", (streams[j].size,), streams[j].unit)
                    for r, o in taps for j in g.streams]
        outputs += [Port(f"{r}__{o}__{streams[j].name}_age", (), "s")
                    for r, o in taps for j in g.streams]
    return outputs


def from_channel(channel: Channel) -> tuple[ChannelTopology, dict[str, float | int]]:
    """The topology and parameter values of the FMU that is this Python channel.

    Parameters
    ----------
    channel : Channel
        A channel block as built, or right after its ``initialize`` (its held samples
        are then the initial values, which become the FMU's).

    Returns
    -------
    topology : ChannelTopology
        With as many down windows per link as the link with the most has (at least 1).
    start : dict of str to float or int
        :func:`start_values` of the block's links, initial values, step, seed and relay.

    """
    topology = ChannelTopology(
        vehicles=channel.vehicles, streams=channel.streams,
        links=tuple((k.sender, k.receiver) for k in channel.links), taps=channel.taps,
        windows=max([1, *[len(k.down) for k in channel.links]]))
    index = {v: i for i, v in enumerate(channel.vehicles)}
    held = channel.held
    initial = {o: {st.name: held[j][index[o], t] for j, st in enumerate(channel.streams)}
               for t, o in enumerate(topology.tracked)}
    return topology, start_values(topology, links=channel.links, initial=initial,
                                  step=channel.h, seed=channel.seed, relay=channel.relay)
