"""The channel's kernel: the channel FMU's C model core, inside the compiled loop.

``export/c/channel_core.c`` reproduces :class:`~cosim_formation.blocks.channel.Channel` bit
for bit (delays, down windows, seeded loss with numpy's PCG64, send rates, relay). Its
topology is fixed at compile time by a generated ``channel_config.h``
(:func:`cosim_formation.export.channel_fmu.config_header`), so the loop's library is built
per channel topology (cached by the hash of the whole source). Every other value (delays,
loss, periods, windows, seed, relay, initial values) is a parameter set here from the
block, as the channel FMU's start values are.

The loop advances the core with its own step counting as the Python channel does
(``channel_core.h``: ``ChCounters``; the FMU passes none) into the block's own
``state.counts`` and ``state.relayed_steps``; at the end of a run
:meth:`ChannelCore.state` gives the block the core's state in the Python channel's layout
(the core's layout is the same: stamps per packet, values only of relayed samples, the
origins' own samples once), so :meth:`Channel.statistics` and :meth:`Channel.get_state`
are those of the plain loop's channel.
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim_formation.blocks.channel import Channel, ChannelState, Ring
from cosim_formation.errors import SimulationError
from cosim_formation.export.block_fmu import C_DIR, Variable
from cosim_formation.export.channel_fmu import ChannelTopology, config_header, from_channel
from cosim_formation.export.channel_fmu import variables as _variables

#: the channel core's files, in the order they go into the loop's source
CORE_FILES = ("channel_pcg64.h", "channel_pcg64.c", "channel_core.h", "channel_core.c")


@functools.lru_cache(maxsize=64)
def variables(topology: ChannelTopology) -> tuple[Variable, ...]:
    """The core's variables of ``topology`` (computed once per topology and process)."""
    return tuple(_variables(topology))


@dataclass
class ChannelKernel:
    """The channel block as the loop runs it.

    Attributes
    ----------
    block : Channel
        The block (its counters are the ones the loop advances).
    topology : ChannelTopology
        Vehicles, streams, links, taps, windows.
    start : dict of str to float or int
        The core's parameter values.
    in_buf, in_vr, out_buf, out_vr : list of int
        Buffer index and core variable of each input element and each output element.

    """

    block: Channel
    topology: ChannelTopology
    start: dict[str, float | int]
    in_buf: list[int]
    in_vr: list[int]
    out_buf: list[int]
    out_vr: list[int]


def channel_kernel(block: Channel, slots: dict[str, tuple[int, tuple[int, ...]]]
                   ) -> ChannelKernel | None:
    """The kernel of a channel block, or None when the core cannot run it."""
    if block.period != 1 or not block.taps:
        return None
    try:
        topology, start = from_channel(block)
    except Exception:  # a channel the FMU's core does not carry: the plain path runs it
        return None
    reference = {v.name: v.reference for v in variables(topology) if v.kind == "Real"}
    in_buf: list[int] = []
    in_vr: list[int] = []
    out_buf: list[int] = []
    out_vr: list[int] = []
    for name, port in block.inputs.items():
        offset, _ = slots[f"{block.name}.{name}"]
        for e in range(port.size):
            in_buf.append(offset + e)
            in_vr.append(reference[f"{name}[{e + 1}]"])
    for name, port in block.outputs.items():
        offset, _ = slots[f"{block.name}.{name}"]
        if name.endswith("_age"):
            out_buf.append(offset)
            out_vr.append(reference[name])
            continue
        for e in range(port.size):
            out_buf.append(offset + e)
            out_vr.append(reference[f"{name}[{e + 1}]"])
    return ChannelKernel(block=block, topology=topology, start=start, in_buf=in_buf,
                         in_vr=in_vr, out_buf=out_buf, out_vr=out_vr)


def core_source(kernel: ChannelKernel) -> str:
    """The channel core's C text for ``kernel``'s topology (local includes inlined)."""
    return _core_source(kernel.topology)


@functools.lru_cache(maxsize=64)
def _core_source(topology: ChannelTopology) -> str:
    parts = [config_header(topology, "{compiled-loop}", list(variables(topology)))]
    for name in CORE_FILES:
        text = (Path(C_DIR) / name).read_text(encoding="utf-8")
        parts.append("\n".join(line for line in text.splitlines()
                               if not line.startswith('#include "')))
    return "\n".join(parts) + "\n#define CL_CHANNEL_CORE 1\n"


class ChannelCore:
    """One instance of the core in the loop's library, started for a run.

    Parameters
    ----------
    lib : ctypes.CDLL
        The loop's library (built with this kernel's topology).
    kernel : ChannelKernel
        The channel.
    t0 : float
        Start time, s.

    Raises
    ------
    SimulationError
        When the core refuses a parameter (named in the message).

    """

    def __init__(self, lib: ctypes.CDLL, kernel: ChannelKernel, t0: float) -> None:
        self._lib = lib
        self.handle = lib.cl_channel_new()
        if not self.handle:
            raise SimulationError(f"block {kernel.block.name!r}: out of memory")
        names = variables(kernel.topology)
        real = ctypes.cast(lib.cl_channel_real(self.handle), ctypes.POINTER(ctypes.c_double))
        integer = ctypes.cast(lib.cl_channel_integer(self.handle),
                              ctypes.POINTER(ctypes.c_int))
        for v in names:
            if v.name in kernel.start:
                if v.kind == "Real":
                    real[v.reference] = float(kernel.start[v.name])
                else:
                    integer[v.reference] = int(kernel.start[v.name])
        #: per group: the flags and stamps of the packets in flight, which the core steps
        #: in place (not copied: in a large formation they are most of the channel)
        self.rings = [_ring_storage(kernel.block, index)
                      for index in range(len(kernel.block.layout.groups))]
        for group, (ok, stamp) in zip(kernel.block.layout.groups, self.rings, strict=True):
            lib.cl_channel_use_ring(self.handle, group.streams[0], ok.ctypes.data,
                                    stamp.ctypes.data, group.length)
        problem = lib.cl_channel_start(self.handle, ctypes.c_double(t0))
        if problem:
            self.close()
            raise SimulationError(f"block {kernel.block.name!r}: the channel core refused "
                                  f"its parameters: {ctypes.string_at(problem).decode()}")
        state = kernel.block.state
        if state.counts.dtype != np.int64 or not state.counts.flags.c_contiguous:
            raise SimulationError(f"block {kernel.block.name!r}: counters are not int64")
        self.counts = state.counts
        self.relayed = state.relayed_steps
        self.kernel, self.t0 = kernel, t0
        layout = kernel.block.layout
        self.lengths = [lib.cl_channel_length(self.handle, j)
                        for j in range(len(layout.streams))]

    def state(self, last_step: int) -> ChannelState:
        """The core's state as the Python channel's, after its update from ``last_step``.

        Parameters
        ----------
        last_step : int
            The last step the core was advanced from (-1: none).

        Returns
        -------
        ChannelState
            Held samples, stamps, rings, the origins' samples, generator, counters and
            routes of the groups of streams, array for array what the Python channel's
            steps would have left.

        """
        block = self.kernel.block
        layout = block.layout
        n, nt = len(layout.vehicles), len(layout.tracked)
        n_relayed = len(layout.relayed_link)
        held, stamp, via, accept, rings, samples = [], [], [], [], [], []
        for group, (ok, ring_stamp) in zip(layout.groups, self.rings, strict=True):
            # copied straight into the group's arrays; the ring is the core's own storage
            j0, length = group.streams[0], self.lengths[group.streams[0]]
            g_held = np.empty((n, nt, group.size))
            g_value = np.empty((length, n_relayed, group.size))
            g_samples = np.empty((nt, length, group.size))
            firsts = (np.empty((n, nt), np.int64), np.empty((n, nt), np.int64),
                      np.empty((n, nt), np.int64))
            for j, columns in zip(group.streams, group.columns, strict=True):
                parts = firsts if j == j0 else (None,) * 3
                self._lib.cl_channel_copy(
                    self.handle, j, group.size, columns.start, g_held.ctypes.data,
                    *(None if a is None else a.ctypes.data for a in parts),
                    g_value.ctypes.data, g_samples.ctypes.data)
            held.append(g_held)
            samples.append(g_samples)
            stamp.append(firsts[0])
            via.append(firsts[1])
            accept.append(firsts[2])
            rings.append(Ring(ok=ok, stamp=ring_stamp, value=g_value))
        words = np.zeros(4, dtype=np.uint64)
        self._lib.cl_channel_rng(self.handle, words.ctypes.data)
        hi, lo, inc_hi, inc_lo = (int(w) for w in words)
        rng = np.random.default_rng()
        rng.bit_generator.state = {"bit_generator": "PCG64",
                                   "state": {"state": hi << 64 | lo, "inc": inc_hi << 64 | inc_lo},
                                   "has_uint32": 0, "uinteger": 0}
        key = None
        if layout.relay == "shortest" and last_step >= 0:
            key = layout.schedule.interval(self.t0 + last_step * layout.h)
        # the block's own state object gives whatever else it holds
        return dataclasses.replace(block.state, held=held, stamp=stamp, via=via, rings=rings,
                                   samples=samples, rng=rng, counts=self.counts,
                                   relayed_steps=self.relayed, route_key=key,
                                   accept_from=accept)

    def close(self) -> None:
        """Free the instance (idempotent)."""
        if self.handle:
            self._lib.cl_channel_free(self.handle)
            self.handle = None


def _ring_storage(block: Channel, index: int) -> tuple[np.ndarray, np.ndarray]:
    """Flags and stamps for group ``index``'s ring: the block's own when they fit.

    The block's state at the start of a run holds an empty ring of the right shape; the
    core takes it over (and initialises it), so the ring is never held twice.
    """
    layout = block.layout
    shape = (layout.groups[index].length, len(layout.links))
    rings = block.state.rings
    ring = rings[index] if index < len(rings) else None
    if ring is not None and ring.ok.shape == shape and ring.ok.dtype == np.bool_ \
            and ring.ok.flags.c_contiguous and ring.stamp.dtype == np.int64 \
            and ring.stamp.shape == (*shape, len(layout.tracked)) \
            and ring.stamp.flags.c_contiguous and ring.ok.flags.writeable \
            and ring.stamp.flags.writeable:
        return ring.ok, ring.stamp
    return (np.zeros(shape, dtype=np.bool_),
            np.empty((*shape, len(layout.tracked)), dtype=np.int64))
