"""The example SSP of two plain FMUs talking through the channel FMU (docs/channel-fmu.md):
ECOS flies it, and the received positions are the Python channel's bit for bit, on the
sender's own positions; the receiver integrates what it received."""

from __future__ import annotations

import numpy as np
from ecos_support import run_ecos

from cosim_formation.blocks.channel import Channel, Link
from cosim_formation.master import Block, Diagram, Master, Port
from cosim_formation.ssp.channel_example import STREAM, ExampleLink, write_channel_example
from cosim_formation.ssp.loader import fly_ssp, read_ssp

AXES = ("x", "y", "z")
LINK = ExampleLink(delay=0.05, loss=0.3, down=((1.0, 1.5),), seed=2**35 + 3)


class Rows(Block):
    """Writes row k of a table at t_k = k h."""

    def __init__(self, name: str, table: np.ndarray, h: float) -> None:
        super().__init__(name, outputs=[Port("y", (table.shape[1],), None)])
        self.table, self.h = table, h

    def output(self, t: float) -> None:
        self.y["y"][...] = self.table[round(t / self.h)]


def test_ecos_flies_two_plain_fmus_through_the_channel(tmp_path, plant_fmus, controller_fmus):
    out = tmp_path / "channel-example.ssp"
    system = write_channel_example(out, sender=plant_fmus["LinearHover"],
                                   receiver=controller_fmus[2]["TrackingErrorIntegrator"],
                                   link=LINK, stop_time=3.0)
    assert system.base_step == system.step == 0.01  # no feedthrough anywhere
    h, steps = system.step, round(system.stop_time / system.step)
    names = ([f"sender::{a}" for a in AXES]
             + [f"channel::receiver__sender__position[{j + 1}]" for j in range(3)]
             + ["channel::receiver__sender__position_age"]
             + [f"receiver::ey_{a}" for a in AXES])
    rows = run_ecos({"ssp": out}, parameters=None, inputs=None, step=h, n_steps=steps,
                    outputs=names)
    sent, received, age, ey = rows[:, :3], rows[:, 3:6], rows[:, 6], rows[:, 7:]

    # the Python channel on the sender's positions as ECOS flew them
    channel = Channel("ch", vehicles=("sender", "receiver"), streams=(STREAM,),
                      links=[Link("sender", "receiver", delays={"position": LINK.delay},
                                  down=LINK.down, loss=LINK.loss)],
                      taps=[("receiver", "sender")], initial={}, step=h, seed=LINK.seed)
    diagram = Diagram().add(channel, Rows("sender", sent, h))
    diagram.connect("sender.y", "ch.sender__position")
    result = Master(diagram, step=h).run(steps * h)
    assert np.array_equal(received, np.asarray(result["ch.receiver__sender__position"]))
    assert np.array_equal(age, np.asarray(result["ch.receiver__sender__position_age"]).ravel())

    # the receiver integrates -(received position) by forward Euler (own position 0, d 0)
    expected = np.vstack([np.zeros(3), -h * np.cumsum(received[:-1], axis=0)])
    np.testing.assert_allclose(ey, expected, rtol=0, atol=1e-12)
    # not trivial: the sender moved, packets were lost, the window held the last sample
    assert np.abs(sent[-1] - sent[0]).max() > 0.1
    assert age.max() >= 0.5 and np.any(np.diff(age) < 0)

    # our master flies the package alike (the plant's integration to rounding)
    ours = fly_ssp(out)
    np.testing.assert_allclose(
        np.asarray(ours["channel.receiver__sender__position_1"]).ravel(), received[:, 0],
        rtol=0, atol=1e-12)
    assert len(read_ssp(out).components) == 3
