"""export-ssp refuses, naming its key, what the package cannot carry (an integrator
tolerance, a plant map, Gauss-Seidel) and carries the rest; the
SSP reader refuses packages it cannot fly."""

from __future__ import annotations

import tomllib
import zipfile
from pathlib import Path

import pytest

from cosim_formation.cli import main
from cosim_formation.errors import CosimError
from cosim_formation.scenario.formations import write_scenario
from cosim_formation.scenario.loader import validate
from cosim_formation.ssp.expressible import ssp_problems
from cosim_formation.ssp.loader import SspError, read_ssp

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "ssp-formation.toml"


def _base() -> dict:
    return tomllib.loads(SCENARIO.read_text())


def _problems(data: dict) -> list[str]:
    return ssp_problems(validate(data, source="test.toml"))


def test_the_ssp_scenario_fits():
    scenario = validate(_base(), source="test.toml")
    assert ssp_problems(scenario) == []


MAP = REPO / "tests" / "fmu" / "models" / "aero2-map.toml"


@pytest.mark.parametrize(("change", "key"), [
    (lambda d: d["vehicles"][0].__setitem__("tolerance", 1e-9), "vehicles[0].tolerance"),
    (lambda d: d["vehicles"][2].__setitem__("plant_map", tomllib.loads(MAP.read_text())),
     "vehicles[2].plant_map"),
    (lambda d: d["simulation"].__setitem__("algorithm", "gauss-seidel"),
     "simulation.algorithm"),
])
def test_each_feature_ssp_cannot_carry_is_refused_by_key(change, key):
    data = _base()
    change(data)
    problems = _problems(data)
    assert len(problems) == 1 and problems[0].startswith(key), problems


@pytest.mark.parametrize("change", [
    lambda d: d["links"][0].__setitem__("delay_states", 0.05),
    lambda d: d["links"][1].update(loss=0.2, rate=50.0, down=[{"start": 2.0}]),
    lambda d: d["links"].pop(1),  # follower2 hears the leader only through follower1
    lambda d: d["simulation"].__setitem__("seed", 2**63 - 1),  # the schema's largest
])
def test_the_channel_carries_every_link(change):
    data = _base()
    change(data)
    assert _problems(data) == []


def test_cli_refuses_listing_every_key(capsys, tmp_path, plant_fmus):
    data = _base()
    data["vehicles"][1]["tolerance"] = 1e-8
    data["simulation"]["algorithm"] = "gauss-seidel"
    scenario = tmp_path / "s.toml"
    write_scenario(data, scenario)
    out = tmp_path / "t.ssp"
    assert main(["export-ssp", str(scenario), "--out", str(out),
                 "--fmu-dir", str(plant_fmus["LinearHover"].parent)]) == 2
    err = capsys.readouterr().err
    for key in ("vehicles[1].tolerance", "simulation.algorithm: 'gauss-seidel'"):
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


def test_a_vehicle_on_a_non_plant_fmu_is_refused_by_key(controller_fmus, plant_fmus,
                                                        package_fmus):
    from cosim_formation.errors import ScenarioError
    from cosim_formation.scenario.loader import LoadedScenario
    from cosim_formation.ssp.system import formation_system

    plants = {"leader": plant_fmus["Nonlinear"], "follower1": controller_fmus[2]["LinkHold"],
              "follower2": plant_fmus["Nonlinear"]}
    loaded = LoadedScenario(path=SCENARIO, scenario=validate(_base(), source="t"), plants=plants)
    with pytest.raises(ScenarioError, match=r"vehicles\[1\].plant: .*missing input 'u1'"):
        formation_system(loaded, fmus=package_fmus)
