"""The channel in the compiled loop: its core's instance and the block's state.

The core (``channel_core.c``) runs the channel in place of the block's Python; these are
the hooks of its :class:`~cosim_formation.master.forms.CoreForm`:

- :func:`prepare`, before the core starts: the core steps the block's own rings of
  packets in flight in place (in a large formation they are most of the channel, so they
  are never held twice) and counts into the block's own counters, as the Python channel
  counts (the FMU counts nothing);
- :func:`state_of`, when the run ends: the core's state becomes the block's, in the Python
  channel's layout (stamps per packet, values only of relayed samples, the origins' own
  samples once: the core's layout is the same), so :meth:`Channel.statistics` and
  :meth:`Channel.get_state` are those of the plain loop's channel.
"""

from __future__ import annotations

import ctypes
import dataclasses

import numpy as np

from cosim_formation.blocks.channel.layout import ChannelLayout
from cosim_formation.blocks.channel.state import ChannelState, Ring
from cosim_formation.errors import SimulationError
from cosim_formation.loop.kernels import CoreHandle

_p = ctypes.c_void_p


def prepare(core: CoreHandle, layout: ChannelLayout, state: ChannelState) -> ChannelState:
    """Give the core the state's rings and counters; returns what the block keeps meanwhile.

    Until the run ends the core holds the state (the block gets it back from
    :func:`state_of`): the initial held samples and rings are not kept twice (the
    counters stay, the core counts into them).
    """
    use_ring = core.function("ch_use_ring", None, _p, ctypes.c_int, _p, _p, ctypes.c_int)
    rings = [_ring_storage(layout, state, index) for index in range(len(layout.groups))]
    for group, (ok, stamp) in zip(layout.groups, rings, strict=True):
        use_ring(core.pointer, group.streams[0], ok.ctypes.data, stamp.ctypes.data,
                 group.length)
    for array in (state.counts, state.relayed_steps):
        if array.dtype != np.int64 or not array.flags.c_contiguous:
            raise SimulationError("channel: its counters are not int64")
    core.function("ch_count_into", None, _p, _p, _p)(
        core.pointer, state.counts.ctypes.data, state.relayed_steps.ctypes.data)
    return dataclasses.replace(
        state, held=[], stamp=[], via=[], rings=[Ring(ok=ok, stamp=stamp, value=np.empty(0))
                                                 for ok, stamp in rings],
        samples=[], accept_from=[])


def state_of(core: CoreHandle, layout: ChannelLayout, kept: ChannelState, *, t0: float
             ) -> ChannelState:
    """The core's state as the block's: array for array what the Python steps leave.

    Held samples, stamps, rings, origins' samples, generator and routes, with the counters
    and rings of ``kept`` (what :func:`prepare` returned).
    """
    n, nt = len(layout.vehicles), len(layout.tracked)
    n_relayed = len(layout.relayed_link)
    length = core.function("ch_stream_length", ctypes.c_int, _p, ctypes.c_int)
    copy = core.function("ch_copy_stream", None, _p, ctypes.c_int, ctypes.c_int,
                         ctypes.c_int, *([_p] * 6))
    held, stamp, via, accept, rings, samples = [], [], [], [], [], []
    for group, ring in zip(layout.groups, kept.rings, strict=True):
        # copied straight into the group's arrays; the ring is the core's own storage
        j0 = group.streams[0]
        size = length(core.pointer, j0)
        g_held = np.empty((n, nt, group.size))
        g_value = np.empty((size, n_relayed, group.size))
        g_samples = np.empty((nt, size, group.size))
        firsts = (np.empty((n, nt), np.int64), np.empty((n, nt), np.int64),
                  np.empty((n, nt), np.int64))
        for j, columns in zip(group.streams, group.columns, strict=True):
            parts = firsts if j == j0 else (None,) * 3
            copy(core.pointer, j, group.size, columns.start, g_held.ctypes.data,
                 *(None if a is None else a.ctypes.data for a in parts),
                 g_value.ctypes.data, g_samples.ctypes.data)
        held.append(g_held)
        samples.append(g_samples)
        stamp.append(firsts[0])
        via.append(firsts[1])
        accept.append(firsts[2])
        rings.append(Ring(ok=ring.ok, stamp=ring.stamp, value=g_value))
    words = np.zeros(4, dtype=np.uint64)
    core.function("ch_rng_state", None, _p, _p)(core.pointer, words.ctypes.data)
    hi, lo, inc_hi, inc_lo = (int(w) for w in words)
    rng = np.random.default_rng()
    rng.bit_generator.state = {"bit_generator": "PCG64",
                               "state": {"state": hi << 64 | lo, "inc": inc_hi << 64 | inc_lo},
                               "has_uint32": 0, "uinteger": 0}
    last = int(core.function("ch_last_step", ctypes.c_int64, _p)(core.pointer))
    key = None
    if layout.relay == "shortest" and last >= 0:
        key = layout.schedule.interval(t0 + last * layout.h)
    # the kept state object gives whatever else it holds
    return dataclasses.replace(kept, held=held, stamp=stamp, via=via, rings=rings,
                               samples=samples, rng=rng, route_key=key, accept_from=accept)


def _ring_storage(layout: ChannelLayout, state: ChannelState, index: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Flags and stamps for group ``index``'s ring: the state's own when they fit.

    The block's state at the start of a run holds an empty ring of the right shape; the
    core takes it over (and initialises it), so the ring is never held twice.
    """
    shape = (layout.groups[index].length, len(layout.links))
    rings = state.rings
    ring = rings[index] if index < len(rings) else None
    if ring is not None and ring.ok.shape == shape and ring.ok.dtype == np.bool_ \
            and ring.ok.flags.c_contiguous and ring.stamp.dtype == np.int64 \
            and ring.stamp.shape == (*shape, len(layout.tracked)) \
            and ring.stamp.flags.c_contiguous and ring.ok.flags.writeable \
            and ring.stamp.flags.writeable:
        return ring.ok, ring.stamp
    return (np.zeros(shape, dtype=np.bool_),
            np.empty((*shape, len(layout.tracked)), dtype=np.int64))
