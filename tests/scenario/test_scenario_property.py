"""Property: malformed and random scenario files end in the tool's own error, never a traceback."""

import copy
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scenario_files import base_scenario, to_toml

from cosim_formation import cli
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.loader import validate

SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

scalars = (st.none() | st.booleans() | st.integers(-10**20, 10**20)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12))
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)


def paths(data, prefix=()):
    """Every path to a value in nested dicts and lists."""
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from paths(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from paths(value, (*prefix, i))


def apply(data, path, action, value):
    data = copy.deepcopy(data)
    if not path:
        return value if action == "replace" else data
    node = data
    for part in path[:-1]:
        node = node[part]
    key = path[-1]
    if action == "delete":
        del node[key]
    elif action == "replace":
        node[key] = value
    elif isinstance(node, dict):
        node[f"extra_{key}"] = value
    else:
        node.append(value)
    return data


@st.composite
def mutated(draw, plant):
    data = base_scenario(plant)
    for _ in range(draw(st.integers(1, 3))):
        all_paths = list(paths(data))
        path = draw(st.sampled_from(all_paths))
        action = draw(st.sampled_from(["delete", "replace", "add"]))
        data = apply(data, path, action, draw(values))
        if not isinstance(data, dict):
            break
    return data


@pytest.fixture(scope="module")
def plant(plant_fmus):
    return plant_fmus["LinearHover"]


@SETTINGS
@given(data=st.data())
def test_loader_accepts_or_raises_its_own_error(data, plant):
    scenario = data.draw(mutated(plant))
    try:
        validate(scenario, source="random.toml")
    except ScenarioError as exc:
        assert str(exc).startswith("random.toml: ")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "random.toml"
        try:
            path.write_text(to_toml(scenario) if isinstance(scenario, dict) else "x = 1",
                            encoding="utf-8")
        except UnicodeEncodeError:
            return
        try:
            load_scenario(path)
        except ScenarioError as exc:
            assert str(path) in str(exc)


@SETTINGS
@given(text=st.text(max_size=300) | st.binary(max_size=300))
def test_random_files_give_the_loaders_error(text):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "noise.toml"
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text, encoding="utf-8", errors="surrogatepass")
        with pytest.raises(ScenarioError) as exc:
            load_scenario(path)
        assert str(path) in str(exc.value)


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_cli_reports_malformed_files_without_a_traceback(data, plant, capsys):
    scenario = data.draw(mutated(plant))
    # make sure the file is malformed: an unknown key on top of the random changes
    if isinstance(scenario, dict):
        scenario["not_a_key"] = 1
        text = to_toml(scenario)
    else:
        text = "[["
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bad.toml"
        try:
            path.write_text(text, encoding="utf-8")
        except UnicodeEncodeError:
            path.write_bytes(b"\xff\xfe")
        out = Path(folder) / "out"
        code = cli.main(["run", str(path), "--out", str(out), "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2
        assert err.startswith("cosim-formation run: error: ")
        assert "Traceback" not in err
        assert not out.exists()


@st.composite
def plausible(draw, plant):
    """Valid-looking scenarios with random numbers; short runs."""
    data = base_scenario(plant, stop_time=0.2)
    small = st.floats(-0.5, 0.5)
    for v in data["vehicles"]:
        v["mass"] = draw(st.floats(0.2, 5.0))
        v["position"] = draw(st.lists(small, min_size=3, max_size=3))
    for link in data["links"]:
        link["delay_states"] = draw(st.floats(0.0, 0.2))
        link["delay_outputs"] = draw(st.floats(0.0, 0.2))
        link["loss"] = draw(st.floats(0.0, 1.0))
        link["rate"] = draw(st.sampled_from([100.0, 50.0, 20.0, 7.0]))
        link["down"] = [{"start": draw(st.floats(0.0, 0.2))}]
    data["command"]["x"] = [draw(st.sampled_from([
        {"kind": "sine", "amplitude": 0.1, "omega": 2.0},
        {"kind": "waypoints", "times": [0.0, 0.1], "points": [0.0, 0.3]},
        {"kind": "step", "value": 0.2, "start": 0.05, "duration": 0.05}]))]
    data["design"] = {"follower_mass": draw(st.floats(0.2, 5.0))}
    data["simulation"]["seed"] = draw(st.integers(0, 2**32))
    return data


@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_cli_flies_random_valid_scenarios_or_says_why(data, plant, capsys):
    scenario = data.draw(plausible(plant))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "random.toml"
        path.write_text(to_toml(scenario), encoding="utf-8")
        out = Path(folder) / "out"
        code = cli.main(["run", str(path), "--out", str(out), "--no-progress",
                         "--no-figures"])
        captured = capsys.readouterr()
        assert "Traceback" not in captured.err
        if code == 0:
            assert (out / "summary.json").exists() and (out / "timeseries.csv").exists()
        else:
            assert code == 2 and captured.err.startswith("cosim-formation run: error: ")
