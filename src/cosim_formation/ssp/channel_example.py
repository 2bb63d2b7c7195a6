"""An example SSP package: two plain FMUs that talk through the channel FMU.

``sender`` is a plant FMU (the plant interface: inputs ``u1..u4``, state outputs
``x, vx, y, ...``) flying on constant inputs; ``channel`` is the channel FMU of one
link ``sender -> receiver`` carrying one stream, ``position`` (x, y, z in m), with a
delay, seeded loss and a down window; ``receiver`` is any FMU with inputs ``yl_x,
yl_y, yl_z`` that takes the position as received (the ``TrackingErrorIntegrator`` of
the Controllers package: ``der(ey) = own position - received position - d``). Neither
FMU knows about the channel: the package only wires the sender's ``x, y, z`` to the
channel's ``sender__position[1..3]`` and the channel's ``receiver__sender__position[1..3]``
to the receiver. The base step follows the timing rule (:mod:`cosim_formation.ssp.timing`):
neither the channel nor the receiver has direct feedthrough, so it is the step h.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cosim_formation.blocks.channel import Link, Stream
from cosim_formation.blocks.channel.spec import ChannelTopology, channel_spec, start_values
from cosim_formation.ssp.system import Component, Connection, SystemSpec, timed_system

AXES = ("x", "y", "z")
STREAM = Stream("position", 3, "m")
TOPOLOGY = ChannelTopology(vehicles=("sender", "receiver"), streams=(STREAM,),
                           links=(("sender", "receiver"),), taps=(("receiver", "sender"),))


@dataclass(frozen=True)
class ExampleLink:
    """The link's values (the channel FMU's parameters).

    Attributes
    ----------
    delay : float
        s, rounded up to whole steps (at least one).
    loss : float
        Probability that a transmission is lost.
    down : tuple of (float, float)
        Down windows ``[start, end)``, s.
    seed : int
        Seed of the loss generator.

    """

    delay: float = 0.05
    loss: float = 0.25
    down: tuple[tuple[float, float], ...] = ((1.0, 1.5),)
    seed: int = 7


def channel_example_system(*, sender: Path, receiver: Path,
                           channel: Callable[..., Path], step: float = 0.01,
                           stop_time: float = 3.0, link: ExampleLink = ExampleLink(),
                           inputs: tuple[float, float, float, float] = (0.2, 0.0, 0.05, 0.0)
                           ) -> SystemSpec:
    """The example system.

    Parameters
    ----------
    sender : Path
        A plant FMU (mass 1 kg, starting at the origin).
    receiver : Path
        An FMU with Real inputs ``yl_x, yl_y, yl_z``.
    channel : callable
        ``channel(spec, values)`` -> the FMU of a core's configuration with those values
        as its defaults, here the channel's (:class:`cosim_formation.ssp.fmus.BlockFmus`).
    step, stop_time : float
        s.
    link : ExampleLink
        The link's values.
    inputs : tuple of 4 floats
        The sender's constant inputs u1..u4 (N, rad/s^2).

    """
    values = start_values(TOPOLOGY, links=[Link("sender", "receiver",
                                                delays={STREAM.name: link.delay},
                                                down=link.down, loss=link.loss)],
                          initial={}, step=step, seed=link.seed)
    components = (
        Component("sender", Path(sender), step,
                  {"m": 1.0, **{f"u{j + 1}": u for j, u in enumerate(inputs)}}),
        Component("channel", channel(channel_spec(TOPOLOGY), values), step, values),
        Component("receiver", Path(receiver), step, {}),
    )
    connections = tuple(
        [Connection(("sender", a), ("channel", f"sender__position[{j + 1}]"))
         for j, a in enumerate(AXES)]
        + [Connection(("channel", f"receiver__sender__position[{j + 1}]"),
                      ("receiver", f"yl_{a}")) for j, a in enumerate(AXES)])
    return timed_system("channel-example", step=step, stop_time=stop_time,
                        components=components, connections=connections,
                        description="two plain FMUs talking through the channel FMU")


def write_channel_example(path: str | os.PathLike[str], *, sender: Path, receiver: Path,
                          link: ExampleLink = ExampleLink(), stop_time: float = 3.0
                          ) -> SystemSpec:
    """Write the example package to ``path``; return its system.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` file.
    sender, receiver : Path
        The two FMUs (see :func:`channel_example_system`).
    link : ExampleLink
        The link's values.
    stop_time : float
        s.

    """
    from cosim_formation.ssp.fmus import BlockFmus
    from cosim_formation.ssp.package import write_ssp

    blocks = BlockFmus()
    try:
        system = channel_example_system(sender=sender, receiver=receiver, channel=blocks,
                                        link=link, stop_time=stop_time)
        write_ssp(system, Path(path))
    finally:
        blocks.close()
    return system
