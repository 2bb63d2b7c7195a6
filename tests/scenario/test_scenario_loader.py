"""Loading scenarios: the paper's files load, bad input names the file, the key, what is allowed."""

import copy
from pathlib import Path

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.control import design_leader, linear_model
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.builder import design
from cosim_formation.scenario.loader import key_name
from role_signals import FOLLOWER_SIGNALS, LEADER_SIGNALS

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_loads(path, linear_fmu):
    loaded = load_scenario(path, fmu_dirs=[linear_fmu.parent])
    names = [v.name for v in loaded.scenario.vehicles]
    assert names == ["leader", "follower1", "follower2"]
    assert all(p.is_file() for p in loaded.plants.values())


def test_table1_numbers_are_the_papers_in_si(linear_fmu):
    sc = load_scenario(SCENARIOS / "paper-table1.toml", fmu_dirs=[linear_fmu.parent]).scenario
    assert sc.leader.position == [0.1, 0.1, 0.1] and sc.leader.mass == 2.0
    assert [f.mass for f in sc.followers] == [0.64, 0.64]
    assert sc.formation.separation["follower1"] == [-0.1, -0.15, -0.05]
    assert sc.formation.switches[0].time == 30.0
    assert sc.formation.switches[0].separation["follower2"] == [-0.3, -0.2, -0.2]
    delays = {(k.sender, k.receiver): (k.delay_states, k.delay_outputs) for k in sc.links}
    assert delays == {("leader", "follower1"): (1.0, 1.0), ("leader", "follower2"): (1.0, 1.0),
                      ("follower1", "follower2"): (2.0, 2.0),
                      ("follower2", "follower1"): (2.0, 2.0)}
    down = next(k for k in sc.links if k.receiver == "follower1" and k.sender == "leader").down
    assert down[0].start == 35.0 and down[0].end is None
    assert sc.simulation.stop_time == 100.0 and sc.simulation.step == 0.01


def test_key_names():
    assert key_name(("vehicles", 0, "mass")) == "vehicles[0].mass"
    assert key_name(()) == "(top level)"


def mutate(data, path, value=None, *, delete=False):
    data = copy.deepcopy(data)
    node = data
    for part in path[:-1]:
        node = node[part]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


BAD = [
    ("unknown top-level key", ("colour",), "red",
     ["colour: unknown key", "allowed: title, description, vehicles"]),
    ("unknown nested key", ("vehicles", 1, "wingspan"), 0.3,
     ["vehicles[1].wingspan: unknown key", "allowed: name, role, plant, mass, position"]),
    ("unknown key in a command term", ("command", "x", 0, "height"), 1.0,
     ["command.x[0].height: unknown key", "allowed: kind, value, start, duration"]),
    ("wrong type", ("vehicles", 0, "mass"), "heavy",
     ["vehicles[0].mass: expected a number, found 'heavy'"]),
    ("boolean for a number", ("simulation", "step"), True,
     ["simulation.step: expected a number, found True"]),
    ("negative delay", ("links", 0, "delay_states"), -1.0,
     ["links[0].delay_states", "greater than or equal to 0", "found -1.0"]),
    ("link to an unknown vehicle", ("links", 1, "receiver"), "follower9",
     ["links[1].receiver: unknown vehicle 'follower9'",
      "vehicles: ['leader', 'follower1', 'follower2']"]),
    ("stop time not a whole number of steps", ("simulation", "stop_time"), 1.005,
     ["simulation.stop_time: 1.005 s is not a whole number of steps of 0.01 s",
      "allowed: a multiple of simulation.step"]),
    ("unknown role", ("vehicles", 2, "role"), "wingman",
     ["vehicles[2].role", "'leader' or 'follower'"]),
    ("unknown command kind", ("command", "z", 0, "kind"), "spiral",
     ["command.z[0]", "'step', 'ramp', 'sine', 'waypoints'"]),
    ("loss above one", ("links", 0, "loss"), 1.5, ["links[0].loss", "less than or equal to 1"]),
    ("rate not a whole number of steps", ("links", 0, "rate"), 30.0,
     ["links[0].rate: 30.0 Hz is not 1 / (a whole number of steps"]),
    ("separation of a non-follower", ("formation", "separation", "leader"), [0.0, 0.0, 0.0],
     ["formation.separation: ['leader'] are not followers"]),
    ("vector of the wrong length", ("vehicles", 0, "position"), [0.0, 1.0],
     ["vehicles[0].position", "at least 3"]),
    ("unknown recorded signal", ("simulation", "record"), ["leader.x", "follower1.colour"],
     ["simulation.record[1]: 'follower1' has no signal 'colour'", "allowed: x, vx"]),
    ("nan", ("vehicles", 0, "mass"), float("nan"), ["vehicles[0].mass", "finite number"]),
]


@pytest.mark.parametrize(("label", "path", "value", "expected"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_names_file_key_and_what_is_allowed(label, path, value, expected, write,
                                                      linear_fmu):
    file = write(mutate(base_scenario(linear_fmu), path, value))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(file)
    message = str(exc.value)
    assert str(file) in message
    for part in expected:
        assert part in message, message


def test_missing_key(write, linear_fmu):
    file = write(mutate(base_scenario(linear_fmu), ("simulation", "stop_time"), delete=True))
    with pytest.raises(ScenarioError, match=r"simulation\.stop_time: required key is missing"):
        load_scenario(file)


def test_missing_fmu_file_names_the_vehicle_key(write, linear_fmu, tmp_path):
    data = mutate(base_scenario(linear_fmu), ("vehicles", 1, "plant"), "NoSuchPlant.fmu")
    file = write(data)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(file, fmu_dirs=[tmp_path / "fmus"])
    message = str(exc.value)
    assert f"{file}: vehicles[1].plant: no FMU file 'NoSuchPlant.fmu'" in message
    assert "build-fmus" in message


def test_plant_found_relative_to_the_scenario_then_in_the_fmu_folders(write, linear_fmu):
    data = base_scenario(linear_fmu)
    for v in data["vehicles"]:
        v["plant"] = linear_fmu.name
    file = write(data)
    with pytest.raises(ScenarioError):
        load_scenario(file, fmu_dirs=[])
    loaded = load_scenario(file, fmu_dirs=[linear_fmu.parent])
    assert loaded.plants["leader"] == linear_fmu.resolve()


def test_every_problem_is_listed_at_once(write, linear_fmu):
    data = mutate(base_scenario(linear_fmu), ("vehicles", 0, "mass"), -2.0)
    data = mutate(data, ("links", 0, "delay_outputs"), "soon")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(write(data))
    message = str(exc.value)
    assert "2 problems" in message
    assert "vehicles[0].mass" in message and "links[0].delay_outputs" in message


def test_unreadable_and_invalid_files(write, tmp_path):
    with pytest.raises(ScenarioError, match=r"no such file .*no shipped scenario"):
        load_scenario(tmp_path / "absent.toml")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(write("vehicles = [\n"))
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"title = '\xe9'\n")
    with pytest.raises(ScenarioError, match="not a UTF-8 text file"):
        load_scenario(bad)


def test_a_follower_without_the_leaders_data_is_refused(write, linear_fmu):
    data = base_scenario(linear_fmu)
    data["links"] = data["links"][:1]
    with pytest.raises(ScenarioError, match="no link brings the leader's data to 'follower2'"):
        load_scenario(write(data))
    data["links"].append({"sender": "follower1", "receiver": "follower2"})
    load_scenario(write(data))  # relayed through follower1
    data["channel"] = {"relay": "none"}
    with pytest.raises(ScenarioError, match="follower2"):
        load_scenario(write(data))


def test_bad_input_writes_nothing_and_the_cli_says_why(write, linear_fmu, tmp_path, capsys):
    file = write(mutate(base_scenario(linear_fmu), ("links", 0, "delay_states"), -0.5))
    out = tmp_path / "out"
    assert cli.main(["run", str(file), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "links[0].delay_states" in err and "Traceback" not in err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_signal_lists_match_what_the_builder_records(linear_fmu, write):
    from cosim_formation.scenario import build

    flight = build(load_scenario(write(base_scenario(linear_fmu))))
    expected = {f"leader.{s}" for s in LEADER_SIGNALS}
    expected |= {f"{f}.{s}" for f in ("follower1", "follower2") for s in FOLLOWER_SIGNALS}
    assert set(flight.signals) == expected


def test_an_fmu_without_the_plant_interface_is_refused(write, linear_fmu, tmp_path):
    import zipfile

    from cosim_formation.scenario import build

    xml = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="NotAPlant" guid="{0}">
  <CoSimulation modelIdentifier="NotAPlant"/>
  <ModelVariables>
    <ScalarVariable name="u1" valueReference="0" causality="input" variability="continuous">
      <Real start="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous">
      <Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>
"""
    fmu = tmp_path / "NotAPlant.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", xml)
    file = write(mutate(base_scenario(linear_fmu), ("vehicles", 2, "plant"), str(fmu)))
    with pytest.raises(ScenarioError) as exc:
        build(load_scenario(file))
    message = str(exc.value)
    assert f"{file}: vehicles[2].plant" in message
    assert "does not offer the plant interface" in message and "'vx'" in message


@pytest.mark.parametrize("method", ["per-axis", "appendix", "tits-yang"])
def test_design_leader_method_reaches_the_leader(write, linear_fmu, method):
    data = base_scenario(linear_fmu)
    data["design"] = {"leader_method": method}
    leader, _ = design(load_scenario(write(data)))
    assert leader.method == method
    expected = design_leader(linear_model(mass=2.0), method=method).K
    np.testing.assert_array_equal(leader.K, expected)


def test_design_appendix_refuses_leader_poles(write, linear_fmu):
    data = base_scenario(linear_fmu)
    data["design"] = {"leader_method": "appendix",
                      "leader_poles": [-1.0 - k for k in range(12)]}
    with pytest.raises(ScenarioError, match=r"design: leader method 'appendix'.*cannot be set"):
        design(load_scenario(write(data)))
