"""The fixed structure of a channel: node and link indices, groups of streams, taps.

A :class:`ChannelLayout` is computed once from the channel's description and never
changes while it runs; the exact stepper reads it and never writes it. What changes
lives in :class:`~cosim_formation.blocks.channel.state.ChannelState`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim_formation.blocks.channel.links import Link, LinkSchedule, Stream, delay_steps
from cosim_formation.errors import BlockParameterError

#: relay policies
RELAY_POLICIES = ("newest", "shortest", "none")


@dataclass(frozen=True)
class StreamGroup:
    """Streams with the same delay on every link: they travel in the same packets.

    Attributes
    ----------
    streams : list of int
        Indices of the streams of the group.
    columns : list of slice
        Each stream's columns in the group's values (``size`` columns in all).
    size : int
        Number of values of one origin in a packet of the group.
    steps : ndarray, shape (n_links,)
        Delay of each link, base steps.
    length : int
        Slots of the group's ring of packets in flight (largest delay + 1).
    slots : ndarray, shape (length, n_links)
        Ring slot of a packet sent at a step k with k % length = m: ``slots[m]``.

    """

    streams: list[int]
    columns: list[slice]
    size: int
    steps: np.ndarray
    length: int
    slots: np.ndarray

    @classmethod
    def of(cls, streams: list[int], sizes: list[int], steps: np.ndarray) -> StreamGroup:
        """Build the group of ``streams`` (sizes ``sizes``) with link delays ``steps``."""
        offsets = np.cumsum([0, *sizes])
        length = int(steps.max()) + 1 if steps.size else 1
        return cls(streams=streams,
                   columns=[slice(int(a), int(b)) for a, b in itertools.pairwise(offsets)],
                   size=int(offsets[-1]), steps=steps, length=length,
                   slots=(np.arange(length)[:, None] + steps[None, :]) % length)


@dataclass(frozen=True)
class ChannelLayout:
    """Indices and constants of one channel (see :func:`channel_layout`).

    Attributes
    ----------
    vehicles : tuple of str
        The nodes, in order (a node is its index in this tuple).
    streams : tuple of Stream
        What each sender sends.
    links : tuple of Link
        The directed links (a link is its index in this tuple).
    relay : str
        Relay policy, one of :data:`RELAY_POLICIES`.
    h : float
        Base step, s.
    delay_steps : list of list of int
        Delay of each link (row) and stream (column), base steps.
    tracked : ndarray, shape (n_tracked,)
        Nodes some tap listens to, sorted; an origin ``o`` below is an index into it.
    sender, receiver : ndarray, shape (n_links,)
        Each link's end nodes.
    link_index : ndarray, shape (n_links,)
        ``arange(n_links)``.
    every_step : bool
        Every link sends at every step.
    periods : ndarray, shape (n_links,)
        Send period of each link, steps.
    loss : ndarray, shape (n_links,)
        Loss probability of each link.
    direct : ndarray, shape (n_links, n_tracked)
        The link's sender is the origin.
    carry : ndarray, shape (n_links, n_tracked)
        The link may carry the origin's samples (never to the origin itself; only the
        sender's own samples without relaying).
    relayed_link, relayed_origin : ndarray, shape (n_relayed,)
        The (link, origin) pairs that may carry an origin's samples relayed by the sender
        (``carry`` and not ``direct``), in row-major order: the packets of these pairs keep
        their values in the rings; a direct pair's value is the origin's own sample.
    pair_index : ndarray, shape (n_links, n_tracked)
        Index of each relayed pair in ``relayed_link`` (-1: not a relayed pair).
    groups : list of StreamGroup
        The groups of streams.
    initial : list of ndarray, shape (n_tracked, size)
        Per group: each origin's value before any sample arrives.
    rounds : list of ndarray
        Round q holds the q-th incoming link of every receiver; packets arriving at one
        receiver at one step are taken round after round, so in link order.
    own : list of (int, int)
        (node, origin) of each sender that is itself a tracked origin.
    senders : tuple of str
        Vehicles that send on some link (each has an input per stream).
    taps : tuple of (str, str)
        (receiver, origin) pairs whose held samples are outputs.
    tap_receiver, tap_origin, tap_origin_node : ndarray, shape (n_taps,)
        Each tap's receiver node, origin (index into ``tracked``) and origin node.
    schedule : LinkSchedule
        When each link is down.

    """

    vehicles: tuple[str, ...]
    streams: tuple[Stream, ...]
    links: tuple[Link, ...]
    relay: str
    h: float
    delay_steps: list[list[int]]
    tracked: np.ndarray
    sender: np.ndarray
    receiver: np.ndarray
    link_index: np.ndarray
    every_step: bool
    periods: np.ndarray
    loss: np.ndarray
    direct: np.ndarray
    carry: np.ndarray
    relayed_link: np.ndarray
    relayed_origin: np.ndarray
    pair_index: np.ndarray
    groups: list[StreamGroup]
    initial: list[np.ndarray]
    rounds: list[np.ndarray]
    own: list[tuple[int, int]]
    senders: tuple[str, ...]
    taps: tuple[tuple[str, str], ...]
    tap_receiver: np.ndarray
    tap_origin: np.ndarray
    tap_origin_node: np.ndarray
    schedule: LinkSchedule


def channel_layout(name: str, *, vehicles: Sequence[str], streams: Sequence[Stream],
                   links: Sequence[Link], taps: Sequence[tuple[str, str]],
                   initial: Mapping[str, Mapping[str, Any]], step: float,
                   relay: str) -> ChannelLayout:
    """Check a channel's description and compute its layout.

    Parameters
    ----------
    name : str
        Block name (for the messages).
    vehicles, streams, links, taps, initial, step, relay
        As for :class:`~cosim_formation.blocks.channel.Channel`.

    Returns
    -------
    ChannelLayout

    Raises
    ------
    BlockParameterError
        An unknown relay policy, a link or a tap naming an unknown vehicle, a tap whose
        receiver is its origin.

    """
    vehicles, streams, links = tuple(vehicles), tuple(streams), tuple(links)
    taps = tuple((str(r), str(o)) for r, o in taps)
    index = _check(name, vehicles, links, taps, relay)
    h = float(step)
    steps = [[delay_steps(k.delays.get(s.name, 0.0), h) for s in streams] for k in links]
    tracked_nodes = sorted({index[o] for _, o in taps})
    position = {node: i for i, node in enumerate(tracked_nodes)}
    tracked = np.asarray(tracked_nodes, dtype=np.int64)
    sender = np.asarray([index[k.sender] for k in links], dtype=np.intp)
    receiver = np.asarray([index[k.receiver] for k in links], dtype=np.intp)
    periods = np.asarray([k.period for k in links], dtype=np.int64)
    direct = tracked[None, :] == sender[:, None]
    carry = tracked[None, :] != receiver[:, None]
    if relay == "none":
        carry &= direct
    groups = [StreamGroup.of(members, [streams[j].size for j in members],
                             np.asarray([row[members[0]] for row in steps], dtype=np.int64))
              for members in _same_delays(steps, len(streams))]
    senders = tuple(v for v in vehicles if any(k.sender == v for k in links))
    relayed_link, relayed_origin = np.nonzero(carry & ~direct)
    pair_index = np.full(carry.shape, -1, dtype=np.intp)
    pair_index[relayed_link, relayed_origin] = np.arange(relayed_link.size)
    return ChannelLayout(
        vehicles=vehicles, streams=streams, links=links, relay=relay, h=h,
        delay_steps=steps, tracked=tracked, sender=sender, receiver=receiver,
        link_index=np.arange(len(links)), every_step=bool(np.all(periods == 1)),
        periods=periods, loss=np.asarray([k.loss for k in links], dtype=float),
        direct=direct, carry=carry, relayed_link=relayed_link.astype(np.intp),
        relayed_origin=relayed_origin.astype(np.intp), pair_index=pair_index, groups=groups,
        initial=[_initial_values(g, tracked_nodes, vehicles, streams, initial)
                 for g in groups],
        rounds=_rounds(receiver),
        own=[(index[v], position[index[v]]) for v in senders if index[v] in position],
        senders=senders, taps=taps,
        tap_receiver=np.asarray([index[r] for r, _ in taps], dtype=np.intp),
        tap_origin=np.asarray([position[index[o]] for _, o in taps], dtype=np.intp),
        tap_origin_node=np.asarray([index[o] for _, o in taps], dtype=np.int64),
        schedule=LinkSchedule(links))


def _check(name: str, vehicles: tuple[str, ...], links: tuple[Link, ...],
           taps: tuple[tuple[str, str], ...], relay: str) -> dict[str, int]:
    if relay not in RELAY_POLICIES:
        raise BlockParameterError(
            f"block {name!r}: relay policy {relay!r}; allowed {RELAY_POLICIES}")
    index = {v: i for i, v in enumerate(vehicles)}
    for link in links:
        for end in (link.sender, link.receiver):
            if end not in index:
                raise BlockParameterError(
                    f"block {name!r}: link {link.label} names unknown vehicle {end!r} "
                    f"(vehicles: {list(vehicles)})")
    for r, o in taps:
        if r not in index or o not in index or r == o:
            raise BlockParameterError(
                f"block {name!r}: tap ({r!r}, {o!r}) must name two different vehicles "
                f"(vehicles: {list(vehicles)})")
    return index


def _same_delays(steps: list[list[int]], n_streams: int) -> list[list[int]]:
    """The streams grouped by their delays on all links, in order of first appearance."""
    groups: dict[tuple[int, ...], list[int]] = {}
    for j in range(n_streams):
        groups.setdefault(tuple(row[j] for row in steps), []).append(j)
    return list(groups.values())


def _initial_values(group: StreamGroup, tracked: list[int], vehicles: tuple[str, ...],
                    streams: tuple[Stream, ...],
                    initial: Mapping[str, Mapping[str, Any]]) -> np.ndarray:
    values = np.zeros((len(tracked), group.size))
    for o, node in enumerate(tracked):
        given = initial.get(vehicles[node], {})
        for j, cols in zip(group.streams, group.columns, strict=True):
            if streams[j].name in given:
                values[o, cols] = np.asarray(given[streams[j].name], dtype=float)
    return values


def _rounds(receiver: np.ndarray) -> list[np.ndarray]:
    incoming: dict[int, int] = {}
    rounds: list[list[int]] = []
    for i, r in enumerate(receiver.tolist()):
        q = incoming.get(r, 0)
        incoming[r] = q + 1
        if q == len(rounds):
            rounds.append([])
        rounds[q].append(i)
    return [np.asarray(q, dtype=np.intp) for q in rounds]
