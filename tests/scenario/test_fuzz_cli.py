"""Mutated scenario files through the command line's main(), in process.

Every example must end with exit 0, 1 or 2 and no traceback nor "unexpected error"; exit 2
writes nothing; a complete run has finite metrics; and a share of the examples must be
accepted and flown (a validator that refuses everything fails this test).

A fixed seed and a bounded count keep it within a minute or two; set the environment
variable COSIM_FUZZ_EXAMPLES for a longer campaign (e.g. 2000).
"""

import copy
import json
import math
import os

import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from scenario_files import base_scenario, to_toml

from cosim_formation import cli

EXAMPLES = int(os.environ.get("COSIM_FUZZ_EXAMPLES", "40"))
KEYPATHS = [
    ("simulation", "step"), ("simulation", "stop_time"), ("simulation", "record_every"),
    ("simulation", "record"), ("simulation", "seed"), ("simulation", "envelope"),
    ("simulation", "wall_time"), ("report", "settle_time"), ("vehicles", 1, "mass"),
    ("vehicles", 0, "position"), ("vehicles", 2, "name"), ("links", 0, "delay_states"),
    ("links", 1, "rate"), ("links", 0, "loss"), ("command", "x", 0, "value"),
    ("design", "Q"), ("design", "R"), ("design", "g"), ("design", "follower_mass"),
    ("disturbances",), ("formation", "separation", "follower1"), ("title",),
    # the one free-form table of the schema, checked by the plant interface
    ("vehicles", 1, "plant_map"), ("vehicles", 1, "plant_map", "variables"),
    ("vehicles", 1, "plant_map", "variables", "x"), ("vehicles", 1, "plant_map", "absent"),
]
EXTREMES = [0, -1, 1, 0.5, 1e-310, 1e-20, 1e300, -1e300, 1e308, 10**7, 10**12, 2**63,
            "", "x", "followers", True, [], [0.1], [[1, 2], [3]], {}, {"kind": "step"},
            [1, 2, 3], 0.001, 0.013, 3.0, 1e-6]


def _mutation():
    value = st.one_of(st.sampled_from(EXTREMES),
                      st.floats(allow_nan=False, allow_infinity=False, width=64),
                      st.integers(min_value=-10**6, max_value=10**6))
    action = st.sampled_from(["set", "delete", "extra"])
    return st.tuples(st.sampled_from(KEYPATHS), action, value)


def _apply(data, mutation):
    path, action, value = mutation
    node = data
    for part in path[:-1]:
        if isinstance(node, dict):
            node = node.setdefault(part, {})
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            return
    last = path[-1]
    if isinstance(node, list):
        if isinstance(last, int) and last < len(node) and action != "delete":
            node[last] = value
        return
    if action == "delete":
        node.pop(last, None)
    elif action == "extra":
        node[f"{last}_extra"] = value
    else:
        node[last] = value


def _files(folder):
    return sorted(p.relative_to(folder) for p in folder.rglob("*"))


@seed(20261215)
@settings(max_examples=EXAMPLES, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(mutations=st.lists(_mutation(), min_size=0, max_size=3))
def test_mutated_scenarios_end_cleanly(mutations, linear_fmu, tmp_path_factory, capsys,
                                       outcomes):
    folder = tmp_path_factory.mktemp("fuzz")
    data = base_scenario(linear_fmu, stop_time=0.5)
    data = copy.deepcopy(data)
    for mutation in mutations:
        _apply(data, mutation)
    path = folder / "scenario.toml"
    try:
        path.write_text(to_toml(data), encoding="utf-8")
    except (TypeError, ValueError, OverflowError):
        return  # not writable as TOML by the helper: nothing to try
    before = _files(folder)
    out = folder / "out"
    code = cli.main(["run", str(path), "--out", str(out), "--no-progress", "--no-figures"])
    err = capsys.readouterr().err
    assert code in (0, 1, 2), err
    assert "Traceback" not in err and cli.UNEXPECTED not in err, err
    outcomes.append(code)
    if code == 2:
        assert _files(folder) == before, err
        return
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is (code == 0)
    if code == 0:
        for metrics in summary["followers"].values():
            for key in ("rms_after_settle", "max_after_settle", "final_error_norm"):
                assert math.isfinite(metrics[key]), (key, summary)


@pytest.fixture(scope="module")
def outcomes():
    codes: list[int] = []
    yield codes
    print("scenario fuzz exit codes:", {c: codes.count(c) for c in set(codes)})
    if len(codes) >= 20:  # a validator that refuses everything fails here
        assert codes.count(0) >= len(codes) // 10, codes
