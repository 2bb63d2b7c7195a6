"""Ports of other dtypes than float64, and a block that ends the run, without FMUs."""

import numpy as np
import pytest

from cosim_formation.errors import DiagramError
from cosim_formation.master import Block, Diagram, Master, Port, simulate
from cosim_formation.master.block import EndRun


class Counter(Block):
    """Outputs k (int64), k odd (bool), "k=<k>" (str), bytes([k]) and t (float64)."""

    def __init__(self):
        super().__init__("c", outputs=[Port("k", (), None, "int64"), Port("odd", (), None, "bool"),
                                       Port("s", (), None, "str"), Port("b", (2,), None, "bytes"),
                                       Port("t", (), "s")])
        self.k = 0

    def initialize(self, t0):
        self.k = 0

    def output(self, t):
        self.y["k"][...] = self.k
        self.y["odd"][...] = self.k % 2 == 1
        self.y["s"][...] = f'k="{self.k}"'
        self.y["b"][0], self.y["b"][1] = bytes([self.k]), b"\xff"
        self.y["t"][...] = t

    def update(self, t, h):
        self.k += 1
        if self.k == 4:
            raise EndRun(f"counter reached 4 at t = {t:g} s", time=t)


class Twice(Block):
    def __init__(self):
        super().__init__("d", inputs=[Port("k", (), None, "int64")],
                         outputs=[Port("k2", (), None, "int64")], feedthrough=["k"])

    def output(self, t):
        self.y["k2"][...] = 2 * self.u["k"]


def test_typed_signals_flow_and_are_recorded_and_a_block_ends_the_run(tmp_path):
    d = Diagram().add(Counter(), Twice()).connect("c.k", "d.k")
    res = simulate(d, step=0.5, stop_time=10.0)
    assert res.complete and res.end_time == 1.5 and res.ended == "counter reached 4 at t = 1.5 s"
    np.testing.assert_array_equal(res["c.k"], [0, 1, 2, 3])
    assert res["c.k"].dtype == np.int64 and res["d.k2"].tolist() == [0, 2, 4, 6]
    assert res["c.odd"].tolist() == [False, True, False, True]
    path = res.write_csv(tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == "time,c.k,c.odd,c.s,c.b[0],c.b[1],c.t,d.k2"
    assert lines[2] == '0.5,1,1,"k=""1""",01,ff,0.5,2'


def test_float64_only_diagrams_keep_the_flat_buffer():
    d = Diagram().add(Counter(), Twice()).connect("c.k", "d.k")
    master = Master(d, step=0.5)
    assert master.buffer.size == 1                      # only c.t is in the flat buffer
    assert set(master.typed) >= {"c.k", "c.odd", "c.s", "c.b", "d.k2", "d.k"}


def test_an_unknown_dtype_is_refused():
    with pytest.raises(DiagramError, match="dtype 'complex'"):
        Port("p", (), None, "complex")


def test_a_result_without_rows_writes_the_header_of_its_typed_ports(tmp_path):
    from cosim_formation.master.recorder import Result

    result = Result(time=np.empty(0), columns=("a.x",), values=np.empty((0, 1)),
                    ports={"a.x": (0, ())}, complete=False,
                    typed={"b.s": np.empty(0, dtype=object),
                           "b.v": np.empty((0, 2), dtype=np.int32)},
                    order=("a.x", "b.s", "b.v"))
    path = result.write_csv(tmp_path / "empty.csv")
    assert path.read_text() == "time,a.x,b.s,b.v[0],b.v[1]\n"
