"""Results writing options: CSV precision and npz, beside the 17-digit CSV they are judged by."""

from __future__ import annotations

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.errors import CosimError
from cosim_formation.master import Result
from cosim_formation.results import write_csv, write_npz, write_table


@pytest.fixture()
def table():
    rng = np.random.default_rng(7)
    time = np.arange(50) * 0.01
    values = rng.normal(size=(50, 3)) * np.array([1.0, 1e-7, 3e5])
    values[3, 1], values[4, 2] = np.nan, -np.inf
    return time, ["a.x", "b.y[0]", "c.z[1,2]"], values


def test_17_digits_is_the_recorders_csv_byte_for_byte(tmp_path, table) -> None:
    time, columns, values = table
    ours = write_csv(tmp_path / "a.csv", time=time, columns=columns, values=values)
    ref = Result(time=time, columns=tuple(columns), values=values, ports={}).write_csv(
        tmp_path / "b.csv")
    assert ours.read_bytes() == ref.read_bytes()
    back = np.loadtxt(ours, delimiter=",", skiprows=1)
    assert np.array_equal(back[:, 1:], values, equal_nan=True)


@pytest.mark.parametrize("digits", [3, 8, 12])
def test_fewer_digits_round_to_that_precision(tmp_path, table, digits) -> None:
    time, columns, values = table
    path = write_csv(tmp_path / "a.csv", time=time, columns=columns, values=values,
                     digits=digits)
    back = np.loadtxt(path, delimiter=",", skiprows=1)[:, 1:]
    finite = np.isfinite(values)
    rel = np.abs(back[finite] - values[finite]) / np.abs(values[finite])
    assert rel.max() <= 0.5 * 10.0 ** (1 - digits)
    assert np.array_equal(np.isnan(back), np.isnan(values))
    assert path.stat().st_size < write_csv(tmp_path / "b.csv", time=time, columns=columns,
                                           values=values).stat().st_size


def test_npz_is_exact(tmp_path, table) -> None:
    time, columns, values = table
    path = write_npz(tmp_path / "a.npz", time=time, columns=columns, values=values)
    with np.load(path, allow_pickle=False) as data:
        assert data["values"].tobytes() == values.tobytes()
        assert data["time"].tobytes() == time.tobytes()
        assert list(data["columns"]) == columns


@pytest.mark.parametrize("kwargs", [{"digits": 0}, {"digits": 18}, {"digits": 2.5},
                                    {"format": "parquet"}])
def test_bad_options_are_refused(tmp_path, table, kwargs) -> None:
    time, columns, values = table
    with pytest.raises(CosimError, match=r"digits|format"):
        write_table(tmp_path / "a", time=time, columns=columns, values=values, **kwargs)
    assert not list(tmp_path.iterdir())


def test_run_writes_npz_with_the_csvs_values(linear_fmu, write, tmp_path) -> None:
    path = write(base_scenario(linear_fmu, stop_time=1.0))
    args = ["run", str(path), "--no-progress", "--no-figures", "--out"]
    assert cli.main([*args, str(tmp_path / "csv")]) == 0
    assert cli.main([*args, str(tmp_path / "npz"), "--results", "npz"]) == 0
    written = sorted(p.name for p in (tmp_path / "npz").iterdir() if not p.name.startswith("."))
    assert written == ["report.html", "summary.json", "timeseries.npz"]
    csv = tmp_path / "csv" / "timeseries.csv"
    header = csv.read_text().splitlines()[0].split(",")
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    with np.load(tmp_path / "npz" / "timeseries.npz") as data:
        assert ["time", *data["columns"]] == header
        assert np.array_equal(data["values"], table[:, 1:], equal_nan=True)
        assert np.array_equal(data["time"], table[:, 0])


def test_run_refuses_bad_digits_before_flying(linear_fmu, write, tmp_path, capsys) -> None:
    path = write(base_scenario(linear_fmu, stop_time=1.0))
    out = tmp_path / "out"
    code = cli.main(["run", str(path), "--no-progress", "--out", str(out), "--digits", "40"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--digits" in err and "1 to 17" in err and str(path) in err
    assert not out.exists()
