"""``analyze`` on a scenario file analyses the controllers ``run`` flies."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from cosim_formation import cli
from cosim_formation.control.analysis import analyze
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.analyze_cli import design_arguments
from cosim_formation.scenario.builder import design

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture()
def scenario(write, linear_fmu):
    """Table 1 with other masses and weights, flown on our linear plant FMU."""

    def _make(method):
        data = tomllib.loads((REPO / "scenarios" / "paper-table1.toml").read_text())
        for vehicle, mass in zip(data["vehicles"], (1.5, 0.8, 0.8), strict=True):
            vehicle["plant"], vehicle["mass"] = str(linear_fmu), mass
        data["design"] = {"method": method, "R": [50.0, 0.2, 20.0, 20.0], "g": 9.8}
        return write(data)

    return _make


@pytest.mark.parametrize("method", ["paper", "from-plant"])
def test_the_analysed_gains_are_those_of_the_run(scenario, method):
    path = scenario(method)
    leader, followers = design(load_scenario(path))
    kwargs = design_arguments(path)
    assert kwargs.pop("compensation") == "none"
    analysis = analyze(**kwargs)
    np.testing.assert_array_equal(analysis.leader.K, leader.K)
    np.testing.assert_array_equal(analysis.follower.K, followers["follower1"].K)
    assert analysis.follower.model.A.shape == (12, 12)


def test_a_whole_scenario_is_checked_as_run_checks_it(write, capsys, tmp_path):
    data = tomllib.loads((REPO / "scenarios" / "paper-table1.toml").read_text())
    data["simulation"]["bogus"] = 1
    assert cli.main(["analyze", str(write(data)), "--out", str(tmp_path / "out")]) == 2
    assert "simulation.bogus: unknown key" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
