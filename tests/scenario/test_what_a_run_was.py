"""A run says what it was (provenance, scenario.toml) and replaces only its own results;
the same holds for every command that writes."""

from __future__ import annotations

import json

import pytest
from scenario_files import base_scenario

from cosim_formation import cli


@pytest.fixture()
def scenario(linear_fmu, write):
    return write(base_scenario(linear_fmu, stop_time=1.0), name="short.toml")


def _run(*args: str) -> int:
    return cli.main(["run", *args, "--no-progress", "--no-figures"])


def test_provenance_and_page_carry_the_command_overrides_and_fmus(
        scenario, plant_fmus, tmp_path):
    """Neither summary.json nor report.html said Nonlinear or the shorter stop time."""
    out = tmp_path / "out"
    nonlinear = plant_fmus["Nonlinear"]
    assert _run(str(scenario), "--plant", f"follower1={nonlinear}", "--stop-time", "0.5",
                "--settle-time", "0.2", "--out", str(out)) == 0
    summary = json.loads((out / "summary.json").read_text())
    prov = summary["provenance"]
    assert prov["version"] == 1 and prov["engine"]["ran"] in ("compiled", "plain")
    assert prov["command"].startswith("cosim-formation run ") and "--stop-time 0.5" in \
        prov["command"]
    assert prov["overrides"] == {"--plant": [f"follower1={nonlinear}"], "--stop-time": 0.5,
                                 "--settle-time": 0.2}
    assert prov["fmus"]["follower1"]["name"] == "Nonlinear.fmu"
    assert prov["fmus"]["leader"]["name"] == "LinearHover.fmu"
    import hashlib

    assert prov["fmus"]["follower1"]["sha256"] == hashlib.sha256(
        nonlinear.read_bytes()).hexdigest()
    assert summary["settle_time"] == 0.2 and summary["stop_time"] == 0.5
    page = (out / "report.html").read_text()
    for text in ("Nonlinear.fmu", "--stop-time", prov["fmus"]["follower1"]["sha256"],
                 f"cosim-formation {prov['package_version']}", "stop_time = 0.5"):
        assert text in page
    assert "settle_time = 0.2" in (out / "scenario.toml").read_text()


def test_scenario_toml_flies_again_to_the_same_timeseries(scenario, plant_fmus, tmp_path):
    first, again = tmp_path / "first", tmp_path / "again"
    assert _run(str(scenario), "--plant", f"follower2={plant_fmus['Nonlinear']}",
                "--stop-time", "0.7", "--out", str(first)) == 0
    assert _run(str(first / "scenario.toml"), "--out", str(again)) == 0
    assert (again / "timeseries.csv").read_bytes() == (first / "timeseries.csv").read_bytes()


def test_results_of_other_options_are_not_replaced_silently(scenario, tmp_path, capsys):
    """run ... --stop-time 40 replaced the earlier results without a word."""
    out = tmp_path / "out"
    assert _run(str(scenario), "--out", str(out)) == 0
    assert _run(str(scenario), "--out", str(out)) == 0  # the same command: replaced
    before = (out / "timeseries.csv").read_bytes()
    capsys.readouterr()
    assert _run(str(scenario), "--stop-time", "0.5", "--out", str(out)) == 2
    err = capsys.readouterr().err
    assert "holds the results of 'run" in err and "--force" in err and "another --out" in err
    assert (out / "timeseries.csv").read_bytes() == before
    assert _run(str(scenario), "--stop-time", "0.5", "--out", str(out), "--force") == 0
    assert (out / "timeseries.csv").read_bytes() != before


@pytest.mark.parametrize("command", [
    ["make-formation", "--followers", "2", "--out"],
    ["fmu", "simulate", "FMU", "--stop-time", "0.1", "--out"],
    ["fmu", "plant-map", "FMU", "--out"],
    ["export-ssp", "ssp-formation", "--fmu-dir", "FMUS", "--out"],
])
def test_files_that_hold_something_else_are_not_replaced(command, linear_fmu, tmp_path,
                                                         capsys):
    """make-formation --out and fmu simulate --out overwrote files silently; every file
    output is held to it (fmu plant-map --out, export-ssp --out)."""
    target = tmp_path / "keep.txt"
    given = {"FMU": str(linear_fmu), "FMUS": str(linear_fmu.parent)}
    args = [given.get(a, a) for a in command] + [str(target)]
    assert cli.main(args) == 0
    assert cli.main(args) == 0  # the same command again replaces its own file
    target.write_text("title = 'my own scenario'\n")
    capsys.readouterr()
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert "already holds a TOML file" in err and "--force" in err
    assert target.read_text() == "title = 'my own scenario'\n"
    assert cli.main([*args, "--force"]) == 0 and b"title = 'my own" not in target.read_bytes()


def test_short_flights_take_a_settle_time_and_say_when_the_window_is_short(
        scenario, tmp_path, capsys):
    """--stop-time before the settle time was refused with no option; one sample made an
    RMS without a word."""
    data = tmp_path / "settled.toml"
    data.write_text(scenario.read_text() + "\n[report]\nsettle_time = 0.9\n")
    assert _run(str(data), "--stop-time", "0.5", "--out", str(tmp_path / "a")) == 2
    assert "--settle-time" in capsys.readouterr().err
    assert _run(str(data), "--stop-time", "0.5", "--settle-time", "0.5",
                "--out", str(tmp_path / "b")) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert "on 1 step," in summary["settle_note"] and "note: the statistics" in out
    assert _run(str(scenario), "--settle-time", "0.1", "--out", str(tmp_path / "c")) == 0
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["settle_note"] is None


def test_fly_from_python_gives_the_summary_run_writes(scenario, tmp_path):
    """fly()'s summary, said to be summary.json's content, lacked the master's algorithm."""
    from cosim_formation.scenario.run import fly

    out = tmp_path / "out"
    assert _run(str(scenario), "--out", str(out)) == 0
    written = json.loads((out / "summary.json").read_text())
    summary = fly(str(scenario)).summary
    assert summary["master"] == written["master"] == {"algorithm": "jacobi", "step": 0.01}
    assert summary["provenance"]["fmus"] == written["provenance"]["fmus"]
