"""``cosim-formation export-ssp``: builds the controller FMUs when none are found, checks
the package against the scenario with ``--check``, refuses a folder without them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from cosim_formation.cli import main

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "ssp-formation.toml"


@pytest.mark.slow
def test_export_builds_the_controllers_and_checks_the_package(tmp_path, monkeypatch, capsys,
                                                                plant_fmus):
    monkeypatch.setattr("cosim_formation.ssp.controllers.default_controller_dirs",
                        lambda: [tmp_path / "none"])
    out = tmp_path / "out" / "formation.ssp"
    assert main(["export-ssp", str(SCENARIO), "--out", str(out), "--check",
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 0
    text = capsys.readouterr().out
    assert "12 FMU instances" in text and out.is_file()
    worst = float(re.search(r"largest difference (\S+) ", text).group(1))
    assert worst <= 1e-9


def test_export_refuses_a_controller_folder_without_the_fmus(tmp_path, capsys, plant_fmus):
    assert main(["export-ssp", str(SCENARIO), "--out", str(tmp_path / "x.ssp"),
                 "--controllers", str(tmp_path),
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 2
    assert "needs ['LeaderStateFeedback.fmu'" in capsys.readouterr().err
    assert not (tmp_path / "x.ssp").exists()
