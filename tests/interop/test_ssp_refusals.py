"""export-ssp refuses every scenario feature SSP cannot reproduce, naming its key, and
the SSP reader refuses packages it cannot fly."""

from __future__ import annotations

import tomllib
import zipfile
from pathlib import Path

import pytest

from cosim_formation.cli import main
from cosim_formation.errors import CosimError
from cosim_formation.scenario.loader import validate
from cosim_formation.ssp.expressible import constant_command, ssp_problems
from cosim_formation.ssp.loader import SspError, read_ssp

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "ssp-formation.toml"


def _base() -> dict:
    return tomllib.loads(SCENARIO.read_text())


def _problems(data: dict) -> list[str]:
    return ssp_problems(validate(data, source="test.toml"))


def test_the_ssp_scenario_fits_and_its_command_is_the_steps():
    scenario = validate(_base(), source="test.toml")
    assert ssp_problems(scenario) == []
    assert constant_command(scenario) == (0.4, 0.1, 0.4)


@pytest.mark.parametrize(("change", "key"), [
    (lambda d: d["command"]["y"].append({"kind": "ramp", "slope": 0.01}), "command.y[1]"),
    (lambda d: d["command"]["x"].__setitem__(0, {"kind": "step", "value": 0.4, "start": 1.0}),
     "command.x[0]"),
    (lambda d: d["formation"].__setitem__("switches", [
        {"time": 3.0, "separation": {"follower1": [0.0, 0.0, 0.0]}}]), "formation.switches"),
    (lambda d: d.__setitem__("disturbances", {"input": [
        {"vehicle": "follower1", "value": [0.01, 0.0, 0.0, 0.0], "start": 1.0}]}),
     "disturbances.input[0]"),
    (lambda d: d.__setitem__("disturbances", {"output": [
        {"vehicle": "follower2", "value": [0.01, 0.0, 0.0], "start": 1.0}]}),
     "disturbances.output[0]"),
    (lambda d: d["links"][0].__setitem__("delay_states", 0.02), "links[0].delay_states"),
    (lambda d: d["links"][1].__setitem__("delay_outputs", 1.0), "links[1].delay_outputs"),
    (lambda d: d["links"][0].__setitem__("down", [{"start": 2.0}]), "links[0].down"),
    (lambda d: d["links"][1].__setitem__("loss", 0.1), "links[1].loss"),
    (lambda d: d["links"][0].__setitem__("rate", 50.0), "links[0].rate"),
    (lambda d: d["links"].pop(1), "links: no link leader -> follower2"),
    (lambda d: d["vehicles"][0].__setitem__("tolerance", 1e-9), "vehicles[0].tolerance"),
    (lambda d: d.setdefault("design", {}).__setitem__("compensation", "model"),
     "design.compensation: 'model'"),
    (lambda d: d["vehicles"][1].__setitem__("compensation", "velocity"),
     "vehicles[1].compensation: 'velocity'"),
    (lambda d: d["simulation"].__setitem__("algorithm", "gauss-seidel"),
     "simulation.algorithm"),
])
def test_each_feature_ssp_cannot_carry_is_refused_by_key(change, key):
    data = _base()
    change(data)
    problems = _problems(data)
    assert len(problems) == 1 and problems[0].startswith(key), problems


def test_links_that_do_not_start_at_the_leader_are_left_out():
    data = _base()
    data["links"].append({"sender": "follower2", "receiver": "follower1", "delay_states": 3.0,
                          "loss": 0.5, "down": [{"start": 1.0, "end": 2.0}]})
    assert _problems(data) == []


def test_cli_refuses_table1_listing_every_key(capsys, tmp_path, plant_fmus):
    out = tmp_path / "t.ssp"
    assert main(["export-ssp", str(REPO / "scenarios" / "paper-table1.toml"), "--out", str(out),
                 "--fmu-dir", str(plant_fmus["LinearHover"].parent)]) == 2
    err = capsys.readouterr().err
    for key in ("command.y[1]: a ramp term", "formation.switches", "disturbances.input[0]",
                "disturbances.output[0]", "links[0].delay_states", "links[0].down"):
        assert key in err
    assert not out.exists()


def test_reader_refuses_what_it_cannot_fly(tmp_path):
    not_zip = tmp_path / "a.ssp"
    not_zip.write_text("no zip")
    with pytest.raises(SspError, match="not an SSP package"):
        read_ssp(not_zip)
    bad = tmp_path / "b.ssp"
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr("SystemStructure.ssd", "<ssd:SystemStructureDescription "
                    'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
                    'version="1.0"/>')
    with pytest.raises(CosimError):
        read_ssp(bad)


def test_a_vehicle_on_a_non_plant_fmu_is_refused_by_key(controller_fmus, plant_fmus):
    from cosim_formation.errors import ScenarioError
    from cosim_formation.scenario.loader import LoadedScenario
    from cosim_formation.ssp.system import formation_system

    plants = {"leader": plant_fmus["Nonlinear"], "follower1": controller_fmus[2]["LinkHold"],
              "follower2": plant_fmus["Nonlinear"]}
    loaded = LoadedScenario(path=SCENARIO, scenario=validate(_base(), source="t"), plants=plants)
    with pytest.raises(ScenarioError, match=r"vehicles\[1\].plant: .*missing input 'u1'"):
        formation_system(loaded, controllers=controller_fmus[2])
