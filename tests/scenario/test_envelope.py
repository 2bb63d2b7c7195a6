"""The flight envelope: a vehicle out of bounds fails the run; complete runs have metrics."""

import json
import math

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.schema import DEFAULT_ENVELOPE


def _run(write, data, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(["run", str(write(data)), "--out", str(out), "--no-progress",
                     "--no-figures"])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text()) if code in (0, 1) else None
    return code, err, summary


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_a_light_follower_on_a_heavy_design_leaves_the_envelope(linear_fmu, write, tmp_path,
                                                                capsys):
    data = base_scenario(linear_fmu, stop_time=60.0)
    data["vehicles"][1]["mass"] = 0.001  # 1 g flown with the 0.64 kg design
    data["design"] = {"follower_mass": 0.64}
    code, _, summary = _run(write, data, tmp_path, capsys)
    assert code == 1 and summary["complete"] is False
    assert "follower1." in summary["error"] and "outside the flight envelope" in summary["error"]
    assert "simulation.envelope." in summary["error"] and "at t = " in summary["error"]
    assert summary["steps"] < 6000


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_a_huge_step_command_fails_instead_of_null_metrics(linear_fmu, write, tmp_path,
                                                           capsys):
    data = base_scenario(linear_fmu, stop_time=2.0)
    data["command"]["x"] = [{"kind": "step", "value": 1e300, "start": 0.5}]
    code, err, _ = _run(write, data, tmp_path, capsys)
    assert code == 2 and "command.x[0].value" in err  # beyond any number the schema allows
    data["command"]["x"] = [{"kind": "step", "value": 1e12, "start": 0.5}]  # the largest
    code, _, summary = _run(write, data, tmp_path, capsys)
    assert code == 1 and summary["complete"] is False
    assert "outside the flight envelope" in summary["error"]
    assert "at t = 0.5" in summary["error"] or "at t = 0.51" in summary["error"]


def test_the_run_stops_at_the_first_step_outside_a_stated_bound(linear_fmu, write, tmp_path,
                                                                 capsys):
    data = base_scenario(linear_fmu, stop_time=4.0)
    reference, _, _, error = fly(load_scenario(write(data, "free.toml")))
    assert error is None
    bound = 0.13  # the leader climbs from 0.1 m to 0.4 m
    names = [f"{v}.{a}" for v in ("leader", "follower1", "follower2") for a in "xyz"]
    outside = np.array([np.abs(reference.signals[n]) > bound for n in names])
    first = int(np.flatnonzero(outside.any(axis=0))[0])
    name = names[int(np.flatnonzero(outside[:, first])[0])]
    assert first > 10
    value = reference.signals[name][first]
    data["simulation"]["envelope"] = {"position": bound}
    code, err, summary = _run(write, data, tmp_path, capsys)
    assert code == 1, err
    t = reference.time[first]
    assert f"{name} = {value:.6g} m at t = {t:.10g} s" in summary["error"]
    assert f"<= {bound:g} m, simulation.envelope.position" in summary["error"]
    assert summary["steps"] == first and summary["recorded_rows"] == first
    assert summary["time_reached"] == pytest.approx(reference.time[first - 1])


def test_a_wall_time_budget_stops_the_run(linear_fmu, write, tmp_path, capsys):
    data = base_scenario(linear_fmu, stop_time=2.0)
    data["simulation"]["wall_time"] = 1e-6
    code, _, summary = _run(write, data, tmp_path, capsys)
    assert code == 1 and "wall-time budget of 1e-06 s is spent" in summary["error"]


def test_the_defaults_are_the_stated_ones():
    assert {"position": 1e4, "speed": 1e3, "attitude": 2 * math.pi,
                                "inputs": 1e4} == DEFAULT_ENVELOPE


def test_a_short_complete_run_has_every_metric(linear_fmu, write, tmp_path, capsys):
    data = base_scenario(linear_fmu, stop_time=1.0)  # shorter than the default 20 s settle
    data["simulation"]["record_every"] = 3
    code, _, summary = _run(write, data, tmp_path, capsys)
    assert code == 0 and summary["complete"]
    assert summary["settle_time"] == pytest.approx(0.99)
    for metrics in summary["followers"].values():
        assert all(math.isfinite(metrics[k]) for k in
                   ("rms_after_settle", "max_after_settle", "final_error_norm"))
    assert summary["steps"] == 100 and summary["recorded_rows"] == 34


def test_a_settle_time_after_the_last_recorded_step_is_refused(linear_fmu, write, tmp_path,
                                                               capsys):
    data = base_scenario(linear_fmu, stop_time=1.0)
    data["report"] = {"settle_time": 5.0}
    code, err, _ = _run(write, data, tmp_path, capsys)
    assert code == 2 and "report.settle_time: 5.0 s is after the last recorded step" in err
    assert not (tmp_path / "out").exists()
