"""Every FMI type, arrays and FMUs that end the run, on hand-written C FMUs, against fmpy.

Tolerances: integer, boolean, string and binary values must be equal; float64 values equal
to 1e-15 relative (both tools read the same FMU at the same communication points).
"""

import csv
import re

import fmpy
import numpy as np
import pytest

from cosim_formation import cli
from cosim_formation.errors import DiagramError
from cosim_formation.fmu import FMUBlock
from cosim_formation.master import Block, Diagram, Port, simulate

H = 0.1


class Const(Block):
    def __init__(self, name, value, dtype="float64"):
        super().__init__(name, outputs=[Port("y", (), None, dtype)])
        self.value = value

    def output(self, t):
        self.y["y"][...] = self.value


def _fly(path, *, stop=1.0, start=None, u=2.0, ki=7, bi=True):
    block = FMUBlock("f", path, start=start)
    d = Diagram().add(Const("cu", u), Const("ck", ki, "int32"), Const("cb", bi, "bool"), block)
    d.connect("cu.y", "f.u").connect("ck.y", "f.ki").connect("cb.y", "f.bi")
    try:
        return block, simulate(d, step=H, stop_time=stop)
    finally:
        block.close()


def test_every_fmi3_type_and_array_is_a_port_of_its_dtype_and_shape(c_fmus):
    b = FMUBlock("f", c_fmus["Types3"])
    dtypes = {name: (p.dtype, p.shape) for name, p in b.outputs.items()}
    assert dtypes["x"] == ("float64", ()) and dtypes["f32"] == ("float32", ())
    assert [dtypes[n][0] for n in ("i8", "u8", "i16", "u16", "i32", "u32", "i64", "u64")] == [
        "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64"]
    assert dtypes["b"] == ("bool", ()) and dtypes["s"] == ("str", ())
    assert dtypes["bin"] == ("bytes", ()) and dtypes["e"] == ("int64", ())
    assert dtypes["a"] == ("float64", (2, 3)) and dtypes["v"] == ("float64", (3,))
    assert b.feedthrough == {"ki", "bi"}
    assert FMUBlock("g", c_fmus["Types3"], start={"n": 5}).outputs["v"].shape == (5,)


def test_fmi3_types_and_arrays_equal_fmpy_and_the_closed_form(c_fmus):
    _, res = _fly(c_fmus["Types3"])
    ref = fmpy.simulate_fmu(str(c_fmus["Types3"]), stop_time=1.0, output_interval=H,
                            start_values={"u": 2.0, "ki": 7, "bi": True})
    assert len(res) == len(ref) == 11
    np.testing.assert_allclose(res.time, ref["time"], rtol=1e-15)
    for name in ("i8", "u8", "i16", "u16", "i32", "u32", "i64", "u64", "e", "b", "ko", "bo"):
        ours = res[f"f.{name}"]
        assert ours.dtype == ref[name].dtype or ours.dtype.kind == ref[name].dtype.kind
        np.testing.assert_array_equal(ours, ref[name], err_msg=name)
    np.testing.assert_array_equal(res["f.f32"], ref["f32"])
    for name in ("x", "a", "v"):
        np.testing.assert_allclose(res[f"f.{name}"], ref[name], rtol=1e-15, err_msg=name)
    k = np.arange(11)
    assert res["f.u64"][3] == 2**64 - 1 - 3                   # beyond float64's integers
    assert list(res["f.s"]) == [f'step {i}, "q"' for i in k]  # not in fmpy's result
    assert list(res["f.bin"]) == [bytes([i, 0xAB, 0]) for i in k]
    assert set(res["f.ko"]) == {14} and not res["f.bo"].any()
    # a dimension set by a structural parameter (fmpy keeps the description's start value)
    _, res4 = _fly(c_fmus["Types3"], start={"n": 4})
    np.testing.assert_allclose(res4["f.v"], np.outer(2.0 * k * H, [1, 2, 3, 4]), rtol=1e-14)


def test_fmi2_types_equal_fmpy(c_fmus):
    _, res = _fly(c_fmus["Types2"])
    ref = fmpy.simulate_fmu(str(c_fmus["Types2"]), stop_time=1.0, output_interval=H,
                            start_values={"u": 2.0, "ki": 7, "bi": True})
    for name in ("count", "mode", "ko", "odd", "bo"):
        np.testing.assert_array_equal(res[f"f.{name}"], ref[name], err_msg=name)
    np.testing.assert_allclose(res["f.x"], ref["x"], rtol=1e-15)
    assert list(res["f.label"]) == [f"step {i}" for i in range(11)]


def test_the_csv_writes_every_type(c_fmus, tmp_path):
    out = tmp_path / "t.csv"
    assert cli.main(["fmu", "simulate", str(c_fmus["Types3"]), "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    with out.open(newline="") as handle:                 # "a[1,2]" is quoted (RFC 4180)
        header = next(csv.reader(handle))
    assert header[:4] == ["time", "x", "f32", "i8"] and "a[1,2]" in header
    assert header[-3:] == ["v[2]", "ko", "bo"]
    assert len(lines) == 12
    row = dict(zip(header, _cells(lines[2]), strict=True))          # t = 0.1, one step
    assert row["u64"] == "18446744073709551614" and row["b"] == "1" and row["bo"] == "1"
    assert row["s"] == '"step 1, ""q"""' and row["bin"] == "01ab00" and row["e"] == "2"
    assert row["a[1,2]"] == "12.1" and row["f32"] == "0.100000001"


def _cells(line):
    """Split a row on the commas outside double quotes, keeping the quotes."""
    return [m.group(0) for m in re.finditer(r'"(?:[^"]|"")*"|[^,]+', line)]


def test_a_wire_between_types_is_refused_naming_both_ends(c_fmus):
    class Sink(Block):
        def __init__(self):
            super().__init__("sink", inputs=[Port("u", (), None)])

    block = FMUBlock("f", c_fmus["Types3"], inputs=[])
    d = Diagram().add(block, Sink()).connect("f.i8", "sink.u")
    with pytest.raises(DiagramError, match=r"type mismatch f.i8 -> sink.u: output type int8, "
                                           r"input type float64"):
        d.check()
    d2 = Diagram().add(FMUBlock("g", c_fmus["Types3"], inputs=[]), Sink())
    d2.connect("g.a", "sink.u")
    with pytest.raises(DiagramError, match=r"shape mismatch g.a -> sink.u"):
        d2.check()


@pytest.mark.parametrize("name", ["Types2", "Types3"])
def test_an_fmu_that_ends_the_simulation_ends_a_complete_run(c_fmus, name):
    _, res = _fly(c_fmus[name], start={"stop_at": 0.55})
    # Types2 refuses the step past stop_at (last successful time 0.5 s): the rows end at
    # 0.5 s; Types3 completes it and then asks to end: its row at 0.6 s is the last
    rows = 6 if name == "Types2" else 7
    assert res.complete and len(res) == rows and res.end_time == res.time[-1]
    words = "asked to end the simulation at t = 0.5 s" if name == "Types2" else \
        "ended the simulation at t = 0.6 s"
    assert "block 'f'" in res.ended and words in res.ended
    ref = fmpy.simulate_fmu(str(c_fmus[name]), stop_time=1.0, output_interval=H,
                            start_values={"u": 2.0, "ki": 7, "bi": True, "stop_at": 0.55})
    # fmpy samples the time at which the FMU stopped (again, for Types2); the rows in
    # common are equal
    np.testing.assert_allclose(res.time, ref["time"][:rows], rtol=1e-15)
    np.testing.assert_allclose(res["f.x"], ref["x"][:rows], rtol=1e-15)
    assert ref["time"][-1] == pytest.approx(0.5 if name == "Types2" else 0.6)


def test_fmu_simulate_and_validate_accept_an_fmu_that_ends_early(c_fmus, tmp_path, capsys):
    out = tmp_path / "e.csv"
    rc = cli.main(["fmu", "simulate", str(c_fmus["Types2"]), "--start", "stop_at=0.35",
                   "--out", str(out)])
    assert rc == 0
    assert len(out.read_text().splitlines()) == 1 + 4            # t = 0, 0.1, 0.2, 0.3
    assert "asked to end the simulation at t = 0.3 s" in capsys.readouterr().err
