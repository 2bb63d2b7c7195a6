"""Everything of a channel that changes while it runs, in one dataclass.

A :class:`ChannelState` is the channel's snapshot: :meth:`ChannelState.copy` is what
``Channel.get_state`` returns and ``Channel.set_state`` takes. Shapes below use the
channel's layout: ``n`` nodes, ``nt`` tracked origins, ``L`` ring slots and ``size``
values per origin of a group, ``n_links`` links, ``n_relayed`` relayed (link, origin)
pairs, ``n_streams`` streams, ``n_taps`` taps.

A packet in flight is its flag and the stamps it carries; its values are not copied into
it when they are the sender's own samples (a direct link from the origin, every packet of
a star): those are the origin's sample of that stamp, kept once per origin in ``samples``
for the ``L`` steps a packet can be in flight. Only samples relayed by another node keep
their values in the rings. So the rings cost 1 + 8 ``nt`` bytes per link and slot, and
values only for the relayed pairs.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from cosim_formation.blocks.channel.layout import ChannelLayout

#: counters kept per link and stream (last axis of ``ChannelState.counts``)
COUNTERS = ("sent", "delivered", "lost", "down", "relayed")


@dataclass
class Ring:
    """The packets in flight of one group of streams, indexed by arrival slot.

    Attributes
    ----------
    ok : ndarray, shape (L, n_links), bool
        A packet is in flight in the slot (sent, not lost, not blocked).
    stamp : ndarray, shape (L, n_links, nt), int64
        Step stamp of each origin's sample the packet carries (-1: not carried). For a
        direct pair it is the step the packet was sent at.
    value : ndarray, shape (L, n_relayed, size)
        The relayed samples the packets carry (pairs ``layout.relayed_link``,
        ``layout.relayed_origin``; 0 where the stamp is -1).

    """

    ok: np.ndarray
    stamp: np.ndarray
    value: np.ndarray


@dataclass
class ChannelState:
    """The run-time state of a channel.

    Attributes
    ----------
    held : list of ndarray, shape (n, nt, size)
        Per group: the newest sample each node holds of each tracked origin.
    stamp : list of ndarray, shape (n, nt), int64
        Per group: the step the held sample was taken at (0: the initial value).
    via : list of ndarray, shape (n, nt), int64
        Per group: the node the held sample came from (-1: the initial value).
    rings : list of Ring
        Per group: the packets in flight.
    samples : list of ndarray, shape (nt, L, size)
        Per group: each tracked origin's own samples of the last L steps, the sample of
        step k in row ``k % L`` (zeros before it was written): the values of the packets
        on direct links.
    rng : numpy.random.Generator
        The loss generator (one uniform number per link and step with sending).
    counts : ndarray, shape (n_links, n_streams, len(COUNTERS)), int64
        Counters per link and stream.
    relayed_steps : ndarray, shape (n_taps, n_streams), int64
        Steps at which a tap's held sample had come through a relay.
    route_key : int or None
        Link-state interval the routes were computed for (``"shortest"`` relay).
    accept_from : list of ndarray, shape (n, nt), int64
        Per group: the node each node takes an origin's samples from (-1: none).

    """

    held: list[np.ndarray]
    stamp: list[np.ndarray]
    via: list[np.ndarray]
    rings: list[Ring]
    samples: list[np.ndarray]
    rng: np.random.Generator
    counts: np.ndarray
    relayed_steps: np.ndarray
    route_key: int | None
    accept_from: list[np.ndarray]

    @classmethod
    def initial(cls, layout: ChannelLayout, *, seed: int) -> ChannelState:
        """The state at the start of a run: initial values held, rings empty, counts zero.

        Parameters
        ----------
        layout : ChannelLayout
            The channel's layout.
        seed : int
            Seed of the loss generator.

        """
        n, nt, n_links = len(layout.vehicles), len(layout.tracked), len(layout.links)
        n_relayed = len(layout.relayed_link)
        groups = layout.groups
        return cls(
            held=[np.broadcast_to(init, (n, *init.shape)).copy() for init in layout.initial],
            stamp=[np.zeros((n, nt), dtype=np.int64) for _ in groups],
            via=[np.full((n, nt), -1, dtype=np.int64) for _ in groups],
            rings=[Ring(ok=np.zeros((g.length, n_links), dtype=bool),
                        stamp=np.full((g.length, n_links, nt), -1, dtype=np.int64),
                        value=np.zeros((g.length, n_relayed, g.size)))
                   for g in groups],
            samples=[np.zeros((nt, g.length, g.size)) for g in groups],
            rng=np.random.default_rng(seed),
            counts=np.zeros((n_links, len(layout.streams), len(COUNTERS)), dtype=np.int64),
            relayed_steps=np.zeros((len(layout.taps), len(layout.streams)), dtype=np.int64),
            route_key=None,
            accept_from=[np.full((n, nt), -1, dtype=np.int64) for _ in groups])

    def copy(self) -> ChannelState:
        """An independent copy (the snapshot)."""
        return copy.deepcopy(self)

