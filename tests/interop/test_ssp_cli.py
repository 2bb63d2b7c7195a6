"""``cosim-formation export-ssp``: builds the controller FMUs with their gains, checks
the package against the scenario with ``--check``; ``--controllers`` carries a folder's
FMUs as they are and says so, and refuses a folder without them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from cosim_formation.cli import main

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "ssp-formation.toml"


@pytest.mark.slow
def test_export_builds_the_controllers_and_checks_the_package(tmp_path, capsys, plant_fmus):
    out = tmp_path / "out" / "formation.ssp"
    assert main(["export-ssp", str(SCENARIO), "--out", str(out), "--check",
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 0
    text = capsys.readouterr().out
    # plants 3, controllers 5, mixers 3, channel, command, formation geometry
    assert "14 FMU instances" in text and out.is_file()
    assert "every FMU carries its component's values as its own defaults" in text
    worst = float(re.search(r"largest difference (\S+) ", text).group(1))
    assert worst <= 1e-9


def test_export_refuses_a_controller_folder_without_the_fmus(tmp_path, capsys, plant_fmus):
    assert main(["export-ssp", str(SCENARIO), "--out", str(tmp_path / "x.ssp"),
                 "--controllers", str(tmp_path),
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 2
    assert "needs ['LeaderStateFeedback.fmu'" in capsys.readouterr().err
    assert not (tmp_path / "x.ssp").exists()


def test_given_controllers_are_carried_as_they_are(tmp_path, capsys, plant_fmus,
                                                  controller_fmus):
    folder = controller_fmus[2]["LeaderStateFeedback"].parent
    out = tmp_path / "given.ssp"
    assert main(["export-ssp", str(SCENARIO), "--out", str(out), "--controllers", str(folder),
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "carried as" in line]
    assert len(lines) == 1
    assert "leader__ctrl (LeaderStateFeedback.fmu)" in lines[0]
    assert "follower1__integrator (TrackingErrorIntegrator.fmu)" in lines[0]


def test_a_plant_of_another_tool_is_carried_as_it_is(tmp_path, capsys, plant_fmus):
    import re
    import tomllib
    import zipfile

    foreign = tmp_path / "Foreign.fmu"
    with zipfile.ZipFile(plant_fmus["LinearHover"]) as src, zipfile.ZipFile(foreign, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'generationTool="[^"]*"', b'generationTool="OtherTool 1.0"',
                              data)
            dst.writestr(item, data)
    text = SCENARIO.read_text().replace('plant = "LinearHover.fmu"',
                                        f'plant = "{foreign}"')
    assert tomllib.loads(text)["vehicles"][1]["plant"] == str(foreign)
    scenario = tmp_path / "foreign.toml"
    scenario.write_text(text)
    out = tmp_path / "foreign.ssp"
    assert main(["export-ssp", str(scenario), "--out", str(out),
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "carried as" in line]
    assert len(lines) == 1 and lines[0].endswith("follower1__plant (Foreign.fmu)")
    with zipfile.ZipFile(out) as zf:
        assert zf.read("resources/Foreign.fmu") == foreign.read_bytes()
        assert 'name="m"' in zf.read("ssv/follower1__plant.ssv").decode()
