"""ECOS flies the channel FMU alone and gives the Python channel's outputs bit for bit."""

from __future__ import annotations

import numpy as np
from ecos_support import run_ecos

from cosim_formation.blocks.channel import Channel, Link, Stream, from_channel
from cosim_formation.blocks.channel.spec import channel_spec
from cosim_formation.export.block_fmu import build_block_fmu
from cosim_formation.master import Block, Diagram, Master, Port

H = 0.05
STEPS = 120
STREAMS = (Stream("states", 4, None), Stream("outputs", 2, "m"))


class Rows(Block):
    """Writes row k of a table at t_k = k h."""

    def __init__(self, name: str, table: np.ndarray) -> None:
        super().__init__(name, outputs=[Port("y", (table.shape[1],), None)])
        self.table = table

    def output(self, t: float) -> None:
        self.y["y"][...] = self.table[round(t / H)]


def _channel() -> Channel:
    links = [Link("L", "A", delays={"states": 0.1, "outputs": 0.07}, down=((2.0, 3.5),),
                  loss=0.3),
             Link("L", "B", delays={"states": 0.05}, loss=0.5, period=2),
             Link("B", "A", delays={"states": 0.15, "outputs": 0.1}),
             Link("A", "B", delays={"outputs": 0.2}, down=((1.0, np.inf),))]
    rng = np.random.default_rng(3)
    initial = {"L": {"states": rng.normal(size=4), "outputs": rng.normal(size=2)}}
    return Channel("ch", vehicles=("L", "A", "B"), streams=STREAMS, links=links,
                   taps=[("A", "L"), ("B", "L")], initial=initial, step=H, seed=2**40 + 5,
                   relay="newest")


def test_ecos_flies_the_channel_fmu_as_our_master_flies_the_channel(tmp_path):
    channel = _channel()
    topology, values = from_channel(channel)
    fmu = build_block_fmu(channel_spec(topology), tmp_path / "Channel.fmu", start=values)
    rng = np.random.default_rng(4)
    tables = {v: rng.normal(size=(STEPS + 1, 6)) for v in topology.senders}

    diagram = Diagram().add(channel)
    for v, rows in tables.items():
        diagram.add(Rows(v, rows))
        for st, cols in (("states", slice(0, 4)), ("outputs", slice(4, 6))):
            diagram.add(_Pick(f"{v}_{st}", cols))
            diagram.connect(f"{v}.y", f"{v}_{st}.x").connect(f"{v}_{st}.y", f"ch.{v}__{st}")
    result = Master(diagram, step=H).run(STEPS * H)

    names = [f"ch::{r}__{o}__{st.name}[{e + 1}]" for r, o in topology.taps
             for st in STREAMS for e in range(st.size)]
    names += [f"ch::{r}__{o}__{st.name}_age" for r, o in topology.taps for st in STREAMS]
    inputs = [f"{st.name}[{e + 1}]" for st in STREAMS for e in range(st.size)]

    def set_inputs(t):
        k = round(t / H)
        return {f"ch::{v}__{name}": tables[v][k, i] for v in topology.senders
                for i, name in enumerate(inputs)}

    got = run_ecos({"ch": fmu}, parameters={}, inputs=set_inputs, step=H, n_steps=STEPS,
                   outputs=names)
    expected = np.column_stack(
        [np.asarray(result[f"ch.{r}__{o}__{st.name}"]).reshape(STEPS + 1, -1)
         for r, o in topology.taps for st in STREAMS]
        + [np.asarray(result[f"ch.{r}__{o}__{st.name}_age"]).reshape(STEPS + 1, 1)
           for r, o in topology.taps for st in STREAMS])
    assert np.array_equal(got, expected)
    # the relay took over on A after L->A went down: some held samples are older than
    # the direct delay
    ages = np.asarray(result["ch.A__L__states_age"]).ravel()
    assert ages.max() > 0.1 + 1e-9


class _Pick(Block):
    def __init__(self, name: str, cols: slice) -> None:
        super().__init__(name, inputs=[Port("x", (6,), None)],
                         outputs=[Port("y", (cols.stop - cols.start,), None)],
                         feedthrough=["x"])
        self.cols = cols

    def output(self, t: float) -> None:
        self.y["y"][...] = self.u["x"][self.cols]
