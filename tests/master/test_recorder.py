"""Recording with decimation, the CSV format and atomic writes."""

import csv

import numpy as np
import pytest
from mock_blocks import Clock, Constant, Integrator

from cosim_formation.errors import DiagramError
from cosim_formation.master import Block, Diagram, Master, Port, Recorder, simulate
from cosim_formation.master import recorder as recorder_module


class Vector(Block):
    """y = [t, 2t] and M = [[t, 1], [2, 3t]]."""

    def __init__(self):
        super().__init__("v", outputs=[Port("y", (2,), ("s", "s")), Port("M", (2, 2), None)])

    def output(self, t):
        self.y["y"][...] = (t, 2 * t)
        self.y["M"][...] = ((t, 1.0), (2.0, 3 * t))


def test_decimation_keeps_every_nth_step():
    h, n = 0.01, 95
    d = Diagram().add(Constant("one", 1.0), Integrator("i")).connect("one.y", "i.u")
    res = simulate(d, step=h, stop_time=n * h, recorder=Recorder(["i.y", "i.u"], every=10))
    k = np.arange(0, n + 1, 10)
    np.testing.assert_array_equal(res.time, k * h)
    np.testing.assert_allclose(res["i.y"], k * h, rtol=1e-13)
    np.testing.assert_array_equal(res["i.u"], np.ones(k.size))   # an input records its source
    assert res.columns == ("i.y", "i.u")


def test_chunks_grow_beyond_the_first(monkeypatch):
    monkeypatch.setattr(recorder_module, "CHUNK_ROWS", 7)
    d = Diagram().add(Clock("c"))
    rec = Recorder()
    master = Master(d, step=0.5, recorder=rec)
    rec.attach(master.buffer, master.slots, t0=0.0, h=0.5, expected_rows=3)
    for k in range(20):
        master.buffer[0] = k
        rec.sample()
    res = rec.result()
    np.testing.assert_array_equal(res["c.y"], np.arange(20.0))
    np.testing.assert_array_equal(res.time, 0.5 * np.arange(20))


def test_csv_format_and_round_trip(tmp_path):
    h = 0.1
    d = Diagram().add(Vector(), Clock("c"))
    res = simulate(d, step=h, stop_time=0.3, recorder=Recorder(["c.y", "v.y", "v.M"]))
    path = res.write_csv(tmp_path / "out.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == 'time,c.y,v.y[0],v.y[1],"v.M[0,0]","v.M[0,1]","v.M[1,0]","v.M[1,1]"'
    with path.open(newline="") as handle:   # a CSV reader sees one name per column
        assert next(csv.reader(handle)) == ["time", "c.y", "v.y[0]", "v.y[1]", "v.M[0,0]",
                                            "v.M[0,1]", "v.M[1,0]", "v.M[1,1]"]
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    t = np.arange(4) * h
    expected = np.column_stack([t, t, t, 2 * t, t, np.ones(4), 2 * np.ones(4), 3 * t])
    np.testing.assert_array_equal(table, expected)   # 17 digits: exact round trip
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_csv_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    res = simulate(Diagram().add(Clock("c")), step=0.1, stop_time=1.0)
    target = tmp_path / "out.csv"
    target.write_text("old\n")

    def broken_savetxt(handle, *args, **kwargs):
        handle.write("time,c.y\n0,0\n")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savetxt", broken_savetxt)
    with pytest.raises(OSError, match="disk full"):
        res.write_csv(target)
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_unknown_recorded_signal_and_bad_decimation():
    d = Diagram().add(Clock("c"))
    with pytest.raises(DiagramError, match=r"unknown signals \['c.z'\]"):
        simulate(d, step=0.1, stop_time=1.0, recorder=Recorder(["c.z"]))
    with pytest.raises(DiagramError, match="every must be"):
        Recorder(every=0)


def test_an_empty_recorder_records_nothing():
    res = simulate(Diagram().add(Clock("c")), step=0.1, stop_time=1.0, recorder=Recorder([]))
    assert len(res) == 0 and res.values.shape == (0, 0)
