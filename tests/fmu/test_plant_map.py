"""A plant with its own names, units and the aerospace sign convention, flown through a
plant mapping, against our Nonlinear plant.

AeroQuad (tests/fmu/models/aero2.c) is written independently of our exporter: Model
Exchange only, positions partly in cm, altitude offset by 10 m, pitch and roll of opposite
sign to the paper's. Tolerance: both plants integrate to rtol 1e-10 (ours inside its FMU,
AeroQuad in the block), so the states agree to 1e-6 in their SI units.
"""

import dataclasses
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenario"))
from scenario_files import base_scenario, to_toml

from cosim_formation import cli
from cosim_formation.errors import PlantInterfaceError, ScenarioError
from cosim_formation.fmu.description import load_description
from cosim_formation.fmu.plant import check_plant_interface
from cosim_formation.fmu.plant_map import PlantMap
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.swap import check_plants, with_plants

MAP_FILE = Path(__file__).parent / "models" / "aero2-map.toml"
STATES = ("x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta", "phi", "dphi")


def _mapping():
    return tomllib.loads(MAP_FILE.read_text())


def _scenario(tmp_path, plant, *, plant_map=None, stop_time=1.5):
    data = base_scenario(plant, stop_time=stop_time)
    if plant_map is not None:
        for vehicle in data["vehicles"]:
            vehicle["plant_map"] = plant_map
    path = tmp_path / "s.toml"
    path.write_text(to_toml(data))
    return load_scenario(path, fmu_dirs=[Path(plant).parent])


def test_a_mapped_aerospace_plant_flies_as_our_plant(c_fmus, plant_fmus, tmp_path):
    ours = _scenario(tmp_path, plant_fmus["Nonlinear"])
    aero = _scenario(tmp_path, c_fmus["Aero2"], plant_map=_mapping())
    check_plants(aero)
    ref, _, _, err_ref = fly(ours)
    rec, _, _, err = fly(aero)
    assert err is None and err_ref is None
    assert len(rec) == len(ref) == 151
    for v in ("leader", "follower1", "follower2"):
        for s in STATES:
            np.testing.assert_allclose(rec.get(v, s), ref.get(v, s), atol=1e-6,
                                       err_msg=f"{v}.{s}")
    assert np.abs(ref.get("leader", "theta")).max() > 1e-3     # the signs were exercised


def test_run_plant_takes_a_plant_map(c_fmus, plant_fmus, tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text(to_toml(base_scenario(plant_fmus["Nonlinear"], stop_time=0.5)))
    out = tmp_path / "out"
    rc = cli.main(["run", str(scenario), "--plant", f"follower1={c_fmus['Aero2']}",
                   "--plant-map", f"follower1={MAP_FILE}", "--out", str(out),
                   "--no-figures", "--no-progress"])
    assert rc == 0
    ref = tmp_path / "ref"
    assert cli.main(["run", str(scenario), "--out", str(ref), "--no-figures",
                     "--no-progress"]) == 0
    a, b = _column(out, "follower1.x"), _column(ref, "follower1.x")
    assert len(a) == 51
    np.testing.assert_allclose(a, b, atol=1e-6)
    # without the mapping the plant is refused, naming what it lacks
    assert cli.main(["run", str(scenario), "--plant", f"follower1={c_fmus['Aero2']}",
                     "--out", str(tmp_path / "no"), "--no-figures"]) == 2
    assert not (tmp_path / "no").exists()


def _column(folder, name):
    path = folder / "timeseries.csv"
    header = path.read_text().splitlines()[0].split(",")
    return np.loadtxt(path, delimiter=",", skiprows=1)[:, header.index(name)]


def test_an_unmapped_or_wrongly_mapped_plant_is_refused_naming_the_variable(c_fmus):
    md = load_description(c_fmus["Aero2"])
    with pytest.raises(PlantInterfaceError, match=r"missing input 'u1'"):
        check_plant_interface(md, where="plant")
    table = _mapping()
    table["variables"]["theta"] = {"name": "pitch_angle", "gain": -1.0}
    with pytest.raises(PlantInterfaceError,
                       match=r"missing output 'pitch_angle' \(mapped to 'theta'\)"):
        check_plant_interface(md, where="plant", mapping=PlantMap.from_table(table, where="m"))
    table = _mapping()
    table["variables"]["x"] = {"name": "north_cm", "gain": 0.01}      # unit not declared
    with pytest.raises(PlantInterfaceError,
                       match=r"'north_cm' \(mapped to 'x'\) has unit 'cm', expected 'm'"):
        check_plant_interface(md, where="plant", mapping=PlantMap.from_table(table, where="m"))
    table = _mapping()
    table["variables"]["u1"] = {"name": "der(alt)"}
    with pytest.raises(PlantInterfaceError,
                       match=r"'der\(alt\)' \(mapped to 'u1'\) is a local, expected input"):
        check_plant_interface(md, where="plant", mapping=PlantMap.from_table(table, where="m"))


@pytest.mark.parametrize(("plant_map", "match"), [
    ({"variables": {"nope": {"name": "a"}}}, "variables.nope: not a plant interface variable"),
    ({"variables": {"x": {"name": "a", "gain": 0.0}}}, "gain must not be 0"),
    ({"variables": {"x": {"name": "a"}, "y": {"name": "a"}}},
     r"FMU variables \['a'\] are mapped twice"),
    ({"variables": {"x": {"gain": 2.0}}}, "needs a 'name'"),
    ({"variables": 5}, "variables: expected a table of interface names, got 5"),
    ({"variables": [1]}, r"variables: expected a table of interface names, got \[1\]"),
    ({"absent": "wind_x"}, "absent: expected a list of wind input names"),
    ({"absent": [1]}, "absent: expected a list of wind input names"),
    ({"absent": ["x"]}, r"absent \['x'\]: only the wind inputs"),
])
def test_a_bad_mapping_in_a_scenario_is_refused(c_fmus, tmp_path, plant_map, match):
    with pytest.raises(ScenarioError, match=match):
        _scenario(tmp_path, c_fmus["Aero2"], plant_map=plant_map)


def test_with_plants_needs_a_plant_for_each_map(c_fmus, plant_fmus, tmp_path):
    loaded = _scenario(tmp_path, plant_fmus["Nonlinear"])
    with pytest.raises(ScenarioError, match="no --plant for vehicle 'leader'"):
        with_plants(loaded, {}, maps={"leader": _mapping()})


def test_fidelity_takes_a_plant_map_per_plant(c_fmus, plant_fmus, tmp_path):
    from cosim_formation.scenario.fidelity import swapped

    loaded = _scenario(tmp_path, plant_fmus["Nonlinear"])
    cases = swapped(loaded, {"aero": c_fmus["Aero2"], "ours": plant_fmus["Nonlinear"]},
                    maps={"aero": _mapping()})
    assert cases["aero"].scenario.vehicle("leader").plant_map == _mapping()
    assert cases["ours"].scenario.vehicle("leader").plant_map is None
    with pytest.raises(ScenarioError, match="does not offer the plant interface"):
        swapped(loaded, {"aero": c_fmus["Aero2"]})
    with pytest.raises(ScenarioError, match=r"--plant-map \['nope'\]"):
        swapped(loaded, {"aero": c_fmus["Aero2"]}, maps={"nope": _mapping()})


def test_a_plant_that_ends_the_simulation_ends_a_complete_scenario_run(c_fmus, tmp_path):
    import json

    from cosim_formation.scenario.run import run_scenario

    loaded = _scenario(tmp_path, c_fmus["AeroEnding2"], plant_map=_mapping(), stop_time=1.0)
    outcome = run_scenario(loaded, out_dir=tmp_path / "out", figures=False)
    assert outcome.complete
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["complete"] is True
    # in the step from 0.24 s the FMU reaches 0.25 s and asks to end: that step is
    # recorded, the rows end at 0.25 s
    assert "ended the simulation at t = 0.25 s, at the end of its step from t = 0.24 s" \
        in summary["ended_early"]
    assert outcome.record.time[-1] == pytest.approx(0.25)
    assert summary["steps"] == 25 and summary["time_reached"] == pytest.approx(0.25)


def test_from_plant_on_a_mapped_plant_gives_our_plants_model(c_fmus, plant_fmus, tmp_path):
    """Aero2 has no directional derivatives: central differences (tolerance 1e-6)."""
    from cosim_formation.control import linear_model_from_plant
    from cosim_formation.scenario.builder import design

    mapping = PlantMap.from_table(_mapping(), where="m")
    for mass in (0.64, 2.0):
        ours = linear_model_from_plant(plant_fmus["Nonlinear"], start={"m": mass})
        aero = linear_model_from_plant(c_fmus["Aero2"], start={"m": mass}, mapping=mapping)
        np.testing.assert_allclose(aero.A, ours.A, atol=1e-6)
        np.testing.assert_allclose(aero.B, ours.B, atol=1e-6)
    loaded = _scenario(tmp_path, c_fmus["Aero2"], plant_map=_mapping())
    data = loaded.scenario.design.model_copy(update={"method": "from-plant"})
    _, followers = design(dataclasses.replace(
        loaded, scenario=loaded.scenario.model_copy(update={"design": data})))
    np.testing.assert_allclose(followers["follower1"].model.B,
                               linear_model_from_plant(plant_fmus["Nonlinear"],
                                                       start={"m": 0.64}).B, atol=1e-6)


def _without_units(source: Path, target: Path, *, rename: dict[str, str]) -> Path:
    """A copy of one of our plant FMUs that declares no unit (and renames some outputs)."""
    import re
    import zipfile

    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = re.sub(r'\s(unit|displayUnit|declaredType)="[^"]*"', "",
                              data.decode("utf-8"))
                text = re.sub(r"<(Unit|Type)Definitions>.*?</\1Definitions>", "", text,
                              flags=re.S)
                for old, new in rename.items():
                    text = text.replace(f'name="{old}"', f'name="{new}"')
                data = text.encode("utf-8")
            zout.writestr(item, data)
    return target


def test_a_plant_without_units_flies_through_a_map_the_package_writes(
        plant_fmus, tmp_path, capsys):
    """'px' has unit None, expected 'm' even with a map; unit = "" refused too; the
    refusal did not mention --plant-map."""
    bare = _without_units(plant_fmus["LinearHover"], tmp_path / "Bare.fmu",
                          rename={"x": "px"})
    scenario = tmp_path / "s.toml"
    scenario.write_text(to_toml(base_scenario(plant_fmus["LinearHover"], stop_time=0.5)))
    run = ["run", str(scenario), "--plant", f"follower1={bare}", "--no-figures",
           "--no-progress"]
    assert cli.main([*run, "--out", str(tmp_path / "no")]) == 2
    err = capsys.readouterr().err
    assert "'vx' declares no unit, expected 'm/s'" in err and "missing output 'x'" in err
    assert "--plant-map VEHICLE=map.toml" in err and "fmu plant-map" in err
    assert 'x = { name = "px", unit = "m" }' in err  # the ready entry for this FMU
    written = tmp_path / "map.toml"
    assert cli.main(["fmu", "plant-map", str(bare), "--out", str(written)]) == 0
    assert cli.main([*run, "--plant-map", f"follower1={written}",
                     "--out", str(tmp_path / "mapped")]) == 0
    assert cli.main(["run", str(scenario), "--out", str(tmp_path / "ours"), "--no-figures",
                     "--no-progress"]) == 0
    np.testing.assert_array_equal(_column(tmp_path / "mapped", "follower1.x"),
                                  _column(tmp_path / "ours", "follower1.x"))
    # unit = "": the FMU declares none, and it is in the interface's unit
    table = tomllib.loads(written.read_text())
    empty = {k: {**v, "unit": ""} if "unit" in v else v for k, v in table["variables"].items()}
    md = load_description(bare)
    check_plant_interface(md, where="p", mapping=PlantMap.from_table(
        {"variables": empty}, where="m"))
