"""Results writing options: CSV precision and npz, beside the 17-digit CSV they are judged by."""

from __future__ import annotations

import re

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


def test_run_writes_npz_and_mat_with_the_csvs_values_and_compare_reads_them(
        linear_fmu, write, tmp_path, capsys) -> None:
    """compare-results refused the npz (not a UTF-8 text file); the mat is new."""
    from scipy.io import loadmat

    from cosim_formation.results import read_table

    path = write(base_scenario(linear_fmu, stop_time=1.0))
    args = ["run", str(path), "--no-progress", "--no-figures", "--out"]
    for kind in ("csv", "npz", "mat"):
        assert cli.main([*args, str(tmp_path / kind), "--results", kind]) == 0
    written = sorted(p.name for p in (tmp_path / "mat").iterdir() if not p.name.startswith("."))
    assert written == ["report.html", "scenario.toml", "summary.json", "timeseries.mat"]
    csv = tmp_path / "csv" / "timeseries.csv"
    header = csv.read_text().splitlines()[0].split(",")
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    for kind in ("npz", "mat"):
        time, columns, values = read_table(tmp_path / kind / f"timeseries.{kind}")
        assert ["time", *columns] == header
        assert np.array_equal(values, table[:, 1:], equal_nan=True)
        assert np.array_equal(time, table[:, 0])
    mat = loadmat(tmp_path / "mat" / "timeseries.mat")  # MATLAB's view: structs
    assert mat["time"].shape == (len(table), 1)
    assert np.array_equal(mat["leader"]["x"][0, 0][:, 0], table[:, header.index("leader.x")])
    capsys.readouterr()
    for a, b in (("npz", "csv"), ("mat", "npz")):
        assert cli.main(["compare-results", str(tmp_path / a / f"timeseries.{a}"),
                         str(tmp_path / b / f"timeseries.{b}"), "--atol", "0"]) == 0
    assert "within the band" in capsys.readouterr().out


def test_mat_names_are_matlab_identifiers(tmp_path) -> None:
    from scipy.io import loadmat

    from cosim_formation.results import read_table
    from cosim_formation.results.mat import MAX_NAME, write_mat

    def is_identifier(name: str) -> bool:  # what MATLAB accepts as a variable or field name
        return bool(re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name)) and len(name) <= MAX_NAME

    columns = ["leader.x", "time.x", "f-1.v[0]", "lone", "9lives.q", "leader.x_"]
    values = np.arange(12.0).reshape(2, 6)
    path = write_mat(tmp_path / "t.mat", time=np.array([0.0, 0.1]), columns=columns,
                     values=values)
    data = loadmat(path, simplify_cells=True)
    names = [k for k in data if not k.startswith("__")]
    assert all(is_identifier(n) for n in names)
    assert all(is_identifier(f) for n in names if isinstance(data[n], dict) for f in data[n])
    _, back, table = read_table(path)
    assert back == columns and np.array_equal(table, values)


def test_octave_loads_the_mat_file(tmp_path) -> None:
    import shutil
    import subprocess

    from cosim_formation.results.mat import write_mat

    if shutil.which("octave") is None:
        pytest.skip("no Octave (Debian: apt-get install octave); scipy.io.loadmat reads it "
                    "in the test above")
    write_mat(tmp_path / "t.mat", time=np.array([0.0, 0.5]), columns=["leader.x", "f1.u1"],
              values=np.array([[1.0, 2.0], [3.25, 4.0]]))
    done = subprocess.run(["octave", "--no-gui", "--quiet", "--eval",
                           "d = load('t.mat'); printf('%g %g %s\\n', d.leader.x(2), "
                           "d.f1.u1(1), d.columns{2});"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert "3.25 2 f1.u1" in done.stdout, done.stdout + done.stderr


def test_report_draws_a_results_folder_again(linear_fmu, write, tmp_path, capsys) -> None:
    """No command redrew the figures or the page from a results folder."""
    from cosim_formation.report.figures import FIGURES

    path = write(base_scenario(linear_fmu, stop_time=1.0))
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--no-progress", "--no-figures", "--out", str(out),
                     "--results", "npz"]) == 0
    series = (out / "timeseries.npz").read_bytes()
    assert cli.main(["report", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert set(FIGURES) <= names and (out / "timeseries.npz").read_bytes() == series
    page = (out / "report.html").read_text()
    assert page.count("<img") == len(FIGURES) and "What was flown" in page
    (out / "scenario.toml").unlink()
    assert cli.main(["report", str(out)]) == 2
    assert "no scenario.toml" in capsys.readouterr().err


def test_run_refuses_bad_digits_before_flying(linear_fmu, write, tmp_path, capsys) -> None:
    path = write(base_scenario(linear_fmu, stop_time=1.0))
    out = tmp_path / "out"
    code = cli.main(["run", str(path), "--no-progress", "--out", str(out), "--digits", "40"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--digits" in err and "1 to 17" in err and str(path) in err
    assert not out.exists()


def test_report_keeps_the_runs_animation_and_title(linear_fmu, write, tmp_path) -> None:
    """`report RESULTS` without --animate deleted the run's animation, and gave an
    untitled scenario another title than the run's page."""
    path = write(base_scenario(linear_fmu, stop_time=1.0), name="untitled.toml")
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--no-progress", "--animate", "--out", str(out)]) == 0
    gif = (out / "animation.gif").read_bytes()
    page = (out / "report.html").read_text()
    assert cli.main(["report", str(out)]) == 0
    again = (out / "report.html").read_text()
    assert (out / "animation.gif").read_bytes() == gif
    assert "<title>untitled</title>" in page and "<title>untitled</title>" in again
    assert again.count("<img") == page.count("<img") and page.count("image/gif") == 1
    assert again.count("image/gif") == 1
