"""One way to name scenarios, campaigns and FMUs in every command, and the messages of the
small things: did you mean, the bad enum value, cannot write, campaign against scenario."""

from __future__ import annotations

import shutil

import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.errors import ScenarioError
from cosim_formation.resources import scenarios_dir
from cosim_formation.scenario import load_scenario


def _error(capsys, *args: str) -> str:
    assert cli.main(list(args)) == 2
    return capsys.readouterr().err


def test_shipped_names_work_in_python_and_in_analyze(plant_fmus, tmp_path, capsys):
    """load_scenario('paper-table1') raised; analyze refused a shipped name."""
    loaded = load_scenario("paper-table1", fmu_dirs=[plant_fmus["LinearHover"].parent])
    assert loaded.path == scenarios_dir() / "paper-table1.toml"
    assert cli.main(["analyze", "paper-table1", "--out", str(tmp_path / "a")]) == 0
    assert "paper-table1.toml" in (tmp_path / "a" / "analysis.json").read_text()


@pytest.mark.parametrize("command", [
    ["analyze", "paper-tabel1"], ["convergence", "paper-tabel1", "--steps", "0.02", "0.01"],
    ["export-ssp", "paper-tabel1"], ["fidelity", "paper-tabel1"], ["run", "paper-tabel1"],
])
def test_every_command_resolves_names_and_lists_both_places(command, tmp_path, capsys,
                                                            monkeypatch):
    monkeypatch.chdir(tmp_path)
    err = _error(capsys, *command)
    assert f"looked for {tmp_path / 'paper-tabel1'}" in err
    assert str(scenarios_dir()) in err and "did you mean 'paper-table1'?" in err


def test_a_campaign_is_not_a_scenario_and_the_reverse(capsys):
    """A campaign given to run listed 11 schema problems."""
    err = _error(capsys, "run", "campaigns/delay-loss-limit")
    assert "this is a campaign" in err and "use 'cosim-formation sweep " \
        "campaigns/delay-loss-limit'" in err and "problems" not in err
    err = _error(capsys, "sweep", "paper-table1")
    assert "this is a scenario" in err and "use 'cosim-formation run paper-table1'" in err


def test_relative_fmu_paths_resolve_alike_in_every_command(linear_fmu, plant_fmus, write,
                                                           tmp_path, capsys, monkeypatch):
    """--plant X=fmus/Nonlinear.fmu fell back to the clone's FMUs; fmu info did not."""
    folder = tmp_path / "mine"
    (folder / "fmus").mkdir(parents=True)
    shutil.copy(plant_fmus["Nonlinear"], folder / "fmus" / "Nonlinear.fmu")
    path = folder / "s.toml"
    path.write_text(write(base_scenario(linear_fmu, stop_time=0.5)).read_text())
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    # the scenario's folder first: its fmus/Nonlinear.fmu
    assert cli.main(["run", str(path), "--plant", "follower1=fmus/Nonlinear.fmu", "--out",
                     "r", "--no-figures", "--no-progress"]) == 0
    # not there, nor in the working folder: refused, naming both; no other folder is used
    (folder / "fmus" / "Nonlinear.fmu").unlink()
    err = _error(capsys, "run", str(path), "--plant", "follower1=fmus/Nonlinear.fmu")
    assert str(folder / "fmus" / "Nonlinear.fmu") in err
    assert str(elsewhere / "fmus" / "Nonlinear.fmu") in err
    err = _error(capsys, "fmu", "info", "fmus/Nonlinear.fmu")
    assert f"looked for {elsewhere / 'fmus' / 'Nonlinear.fmu'};" in err
    (elsewhere / "fmus").mkdir()
    shutil.copy(plant_fmus["Nonlinear"], elsewhere / "fmus" / "Nonlinear.fmu")
    assert cli.main(["fmu", "info", "fmus/Nonlinear.fmu"]) == 0
    assert cli.main(["run", str(path), "--plant", "follower1=fmus/Nonlinear.fmu", "--out",
                     "r2", "--no-figures", "--no-progress"]) == 0


def test_did_you_mean_and_the_bad_enum_value(linear_fmu, write, tmp_path, capsys):
    data = base_scenario(linear_fmu)
    data["simulation"]["stop_tme"] = 1.0
    data["vehicles"][0]["role"] = "leeder"
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(data))
    message = str(info.value)
    assert "simulation.stop_tme: unknown key (did you mean 'stop_time'?)" in message
    assert "found 'leeder' (did you mean 'leader'?)" in message
    path = write(base_scenario(linear_fmu, stop_time=0.5))
    err = _error(capsys, "run", str(path), "--plant", f"folower1={linear_fmu}")
    assert "no vehicle 'folower1'" in err and "did you mean 'follower1'?" in err
    with pytest.raises(SystemExit):
        cli.main(["rn", str(path)])
    assert "did you mean 'run'?" in capsys.readouterr().err


def test_an_unwritable_output_says_cannot_write(linear_fmu, write, capsys):
    """--out /proc/x gave a message about disk space."""
    path = write(base_scenario(linear_fmu, stop_time=0.5))
    err = _error(capsys, "run", str(path), "--out", "/proc/cosim-x")
    assert "cannot write /proc/cosim-x:" in err and "disk" not in err


def test_progress_bars_only_on_a_terminal(linear_fmu, plant_fmus, write, tmp_path, capsys):
    """fidelity drew its progress bar into a redirected stderr."""
    path = write(base_scenario(linear_fmu, stop_time=0.5))
    assert cli.main(["fidelity", str(path), "--plant", f"a={linear_fmu}", "--plant",
                     f"b={plant_fmus['Nonlinear']}", "--out", str(tmp_path / "f")]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err and "step/s" not in err
