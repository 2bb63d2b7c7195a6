"""Results in the FMI cross-check form: our recorder's CSV, fmpy's CSV, and their comparison."""

from __future__ import annotations

import fmpy
import numpy as np
import pytest
from fmpy.util import write_csv

from cosim_formation.cli import main
from cosim_formation.fmu import PlantBlock
from cosim_formation.fmu.plant import OUTPUTS
from cosim_formation.master import Block, Diagram, Master, Port
from cosim_formation.ssp.crosscheck import (
    ResultFileError,
    ResultTable,
    compare_results,
    read_result_csv,
)

STEP = 0.01
STOP = 4.0
TIMES = np.round(np.arange(0.0, STOP + STEP / 2, STEP), 12)


def u_of(t):
    t = np.asarray(t, dtype=float)
    return np.stack([0.2 * np.sin(1.3 * t), 0.01 * np.cos(0.4 * t), 0.004 * np.sin(0.7 * t),
                     -0.003 * np.cos(0.5 * t)], axis=-1)


class Commands(Block):
    def __init__(self) -> None:
        super().__init__("commands", outputs=[Port("U", (4,), None)])

    def output(self, t: float) -> None:
        self.y["U"][...] = u_of(t)


@pytest.fixture(scope="module")
def master_csv(plant_fmus, tmp_path_factory):
    plant = PlantBlock("plant", plant_fmus["Nonlinear"], vector=True, start={"x0": 1.0})
    diagram = Diagram().add(Commands(), plant).connect("commands.U", "plant.U")
    try:
        result = Master(diagram, step=STEP).run(STOP)
    finally:
        plant.close()
    return result, result.write_csv(tmp_path_factory.mktemp("csv") / "master.csv")


def test_recorder_csv_is_in_the_cross_check_form(master_csv):
    result, path = master_csv
    assert path.read_text().splitlines()[0].startswith("time,")
    table = read_result_csv(path)
    assert table.names == result.columns
    np.testing.assert_array_equal(table.time, result.time)
    np.testing.assert_array_equal(table.values, result.values)  # 17 digits: exact


def test_fmpy_simulate_fmu_agrees_with_our_master(plant_fmus, master_csv, tmp_path):
    signals = np.zeros(len(TIMES), dtype=[("time", float), ("u1", float), ("u2", float),
                                          ("u3", float), ("u4", float)])
    signals["time"] = TIMES
    for i in range(4):
        signals[f"u{i + 1}"] = u_of(TIMES)[:, i]
    fmpy_result = fmpy.simulate_fmu(str(plant_fmus["Nonlinear"]), stop_time=STOP,
                                    output_interval=STEP, start_values={"x0": 1.0},
                                    input=signals, output=list(OUTPUTS))
    write_csv(tmp_path / "fmpy.csv", fmpy_result)  # fmpy's own cross-check CSV
    reference = read_result_csv(tmp_path / "fmpy.csv")
    assert reference.names == tuple(OUTPUTS)
    ours = read_result_csv(master_csv[1])
    columns = {f"plant.X[{i}]": name for i, name in enumerate(OUTPUTS)}
    comparison = compare_results(ours, reference, atol=1e-9, columns=columns)
    assert comparison.passed, str(comparison)
    assert comparison.n_points == len(TIMES)
    assert max(comparison.max_error.values()) <= 1e-9
    assert np.abs(ours.column("plant.X[0]")[-1] - 1.0) > 0.01  # the vehicle moved


def table(time, **columns):
    return ResultTable(time=np.asarray(time, float), names=tuple(columns),
                       values=np.column_stack(list(columns.values())).astype(float))


def test_band_finds_the_worst_column_and_time():
    t = np.linspace(0.0, 1.0, 11)
    reference = table(t, a=np.sin(t), b=10 * t)
    bumped = 10 * t
    bumped[7] += 2e-9
    result = table(t, a=np.sin(t), b=bumped)
    assert compare_results(result, reference, atol=3e-9).passed
    failed = compare_results(result, reference, atol=1e-9)
    assert not failed.passed
    assert failed.worst == "b" and failed.worst_time == pytest.approx(0.7)
    assert failed.max_error["b"] == pytest.approx(2e-9, rel=1e-6) and failed.max_error["a"] == 0
    assert compare_results(result, reference, rtol=1e-9, atol=0.0).passed  # |b| = 7 there
    assert "OUTSIDE" in str(failed)


def test_reference_is_interpolated_onto_the_result_times():
    coarse = table([0.0, 1.0, 2.0], y=[0.0, 2.0, 4.0])
    fine = table(np.linspace(0.0, 2.0, 41), y=np.linspace(0.0, 4.0, 41))
    assert compare_results(fine, coarse, atol=1e-12).passed
    nan = table([0.0, 1.0], y=[0.0, np.nan])
    assert not compare_results(nan, table([0.0, 1.0], y=[0.0, 1.0])).passed


def test_errors_name_the_problem(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,a\n0,1\n")
    with pytest.raises(ResultFileError, match="line 1: the first column must be 'time'"):
        read_result_csv(bad)
    bad.write_text("time,a\n0,1\n1\n")
    with pytest.raises(ResultFileError, match="line 3: 1 values for 2 columns"):
        read_result_csv(bad)
    bad.write_text("time,a\n1,1\n0,1\n")
    with pytest.raises(ResultFileError, match="line 3: time decreases"):
        read_result_csv(bad)
    one = table([0.0, 1.0], a=[0.0, 1.0])
    with pytest.raises(ResultFileError, match="no column to compare"):
        compare_results(one, table([0.0, 1.0], b=[0.0, 1.0]))
    with pytest.raises(ResultFileError, match="outside the reference's time span"):
        compare_results(table([0.0, 2.0], a=[0.0, 1.0]), one)
    with pytest.raises(ResultFileError, match="no column 'c'"):
        compare_results(one, one, columns=["c"])


def write_result_csv(path, time, columns):
    """``time`` and ``columns`` (name -> values) in the cross-check form, names quoted."""
    header = ",".join(f'"{name}"' for name in ("time", *columns))
    np.savetxt(path, np.column_stack([time, *columns.values()]), delimiter=",",
               header=header, comments="", fmt="%.17g")


def test_compare_results_command(tmp_path, capsys):
    t = np.linspace(0.0, 1.0, 5)
    write_result_csv(tmp_path / "ref.csv", t, {"plant::x": t ** 2})
    write_result_csv(tmp_path / "ok.csv", t, {"plant.X[0]": t ** 2 + 1e-12})
    assert read_result_csv(tmp_path / "ref.csv").names == ("plant::x",)
    args = ["compare-results", str(tmp_path / "ok.csv"), str(tmp_path / "ref.csv"),
            "--column", "plant.X[0]=plant::x"]
    assert main(args) == 0
    assert "within the band" in capsys.readouterr().out
    assert main([*args, "--atol", "1e-13"]) == 1
    assert main(["compare-results", str(tmp_path / "ok.csv"), str(tmp_path / "no.csv")]) == 2
    assert "no result file" in capsys.readouterr().err
