"""The communication channel between the vehicles, as one block.

Modules, each with one job (none reaches into another's private attributes):

- :mod:`~cosim_formation.blocks.channel.links`: streams, links, delays in whole steps, the
  schedule of down windows;
- :mod:`~cosim_formation.blocks.channel.layout`: the fixed structure (indices, groups of
  streams with the same delays, taps);
- :mod:`~cosim_formation.blocks.channel.state`: everything that changes while it runs, one
  dataclass whose copy is the snapshot;
- :mod:`~cosim_formation.blocks.channel.routing`: least-delay routes;
- :mod:`~cosim_formation.blocks.channel.exact`: the exact stepper (the reference, the
  plain path);
- :mod:`~cosim_formation.blocks.channel.block`: the :class:`Channel` block over them;
- ``channel_core.c``: the channel once in C (``native/block_core.h``), bit for bit the
  exact stepper, compiled into the compiled step loop and into the channel FMU;
  :mod:`~cosim_formation.blocks.channel.spec` its configuration and values,
  :mod:`~cosim_formation.blocks.channel.kernel` its hooks in the compiled loop.

The model is written down in ``docs/channel.md``.
"""

from cosim_formation.blocks.channel.block import Channel, from_channel
from cosim_formation.blocks.channel.layout import RELAY_POLICIES, ChannelLayout
from cosim_formation.blocks.channel.links import Link, LinkSchedule, Stream, delay_steps
from cosim_formation.blocks.channel.routing import least_delay_predecessors
from cosim_formation.blocks.channel.state import ChannelState, Ring

__all__ = [
    "RELAY_POLICIES",
    "Channel",
    "ChannelLayout",
    "ChannelState",
    "Link",
    "LinkSchedule",
    "Ring",
    "Stream",
    "delay_steps",
    "from_channel",
    "least_delay_predecessors",
]
