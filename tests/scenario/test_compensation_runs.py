"""Delay compensation flown: none unchanged, model exact between command changes, errors."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.control.compensation_analysis import formation_error_response
from cosim_formation.report import formation_error
from cosim_formation.scenario import load_scenario, run_scenario
from cosim_formation.scenario.flying import fly

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def with_mode(data, mode):
    data = copy.deepcopy(data)
    data.setdefault("design", {})["compensation"] = mode
    return data


def test_none_is_the_paper_law_bit_for_bit(linear_fmu, write):
    data = base_scenario(linear_fmu, stop_time=4.0)
    data["links"][0]["loss"] = 0.3
    default, flight, _, _ = fly(load_scenario(write(data)))
    explicit, flight_none, _, _ = fly(load_scenario(write(with_mode(data, "none"))))
    assert default.signals.keys() == explicit.signals.keys()
    for name, values in default.signals.items():
        np.testing.assert_array_equal(values, explicit.signals[name], err_msg=name)
    for f in (flight, flight_none):
        assert not any(name.startswith("prediction") for name in f.blocks)
        assert [s.name for s in f.channel.streams] == ["states", "outputs"]
    # a compensating run does differ (the test can fail)
    model, _, _, _ = fly(load_scenario(write(with_mode(data, "model"))))
    assert np.abs(model.positions("follower1") - default.positions("follower1")).max() > 1e-4


def test_model_prediction_is_exact_between_command_changes(linear_fmu, write):
    """Steps, a ramp, a lossy link: the predicted leader equals the flown leader to 1e-9 m
    except while a step of the command is younger than the data's age."""
    data = base_scenario(linear_fmu, stop_time=12.0)
    data["command"]["x"] = [{"kind": "step", "value": 0.4},
                            {"kind": "step", "value": -0.2, "start": 5.0}]
    data["links"] = [
        {"sender": "leader", "receiver": "follower1", "delay_states": 0.5,
         "delay_outputs": 0.5},
        {"sender": "leader", "receiver": "follower2", "delay_states": 1.0,
         "delay_outputs": 1.0, "loss": 0.5},
    ]
    record, _, _, error = fly(load_scenario(write(with_mode(data, "model"))))
    assert error is None
    leader = record.positions("leader")
    for f in ("follower1", "follower2"):
        predicted = record.stack(f, ("leader_pred_x", "leader_pred_y", "leader_pred_z"))
        age = record.get(f, "age_states")
        miss = np.linalg.norm(predicted - leader, axis=1)
        # the step at 5 s lies between the sample's time and now
        inside = (record.time - age < 5.0 - 1e-9) & (record.time >= 5.0 - 1e-9)
        assert miss[~inside].max() < 1e-9, f
        assert miss[inside].max() > 1e-5, f  # the step is not known before it arrives
        assert age.max() > (1.05 if f == "follower2" else 0.45)  # held over lost samples


def test_velocity_extrapolation_is_exact_for_a_steady_ramp(linear_fmu, write):
    """Once the leader moves at constant velocity, extrapolation gives its present position."""
    data = base_scenario(linear_fmu, stop_time=90.0)
    record, _, _, _ = fly(load_scenario(write(with_mode(data, "velocity"))))
    leader = record.positions("leader")
    late = record.time >= 85.0
    for f in ("follower1", "follower2"):
        predicted = record.stack(f, ("leader_pred_x", "leader_pred_y", "leader_pred_z"))
        received = record.stack(f, ("leader_x", "leader_y", "leader_z"))
        assert np.abs(received[late] - leader[late]).max() > 1e-3  # 0.3 s at 1 cm/s
        # the leader's slowest pole (-0.17/s) has died out to ~1e-8 m/s^2 by 85 s
        assert np.abs(predicted[late] - leader[late]).max() < 1e-7


def test_formation_error_of_a_sine_matches_the_frequency_response(linear_fmu, write):
    """The steady sine of Fig. 8's kind: the error amplitude is the analysis's |E(jw)|."""
    w, amplitude, delay = 0.3, 0.2, 1.0
    data = base_scenario(linear_fmu, stop_time=90.0)
    data["command"]["y"] = [{"kind": "sine", "amplitude": amplitude, "omega": w}]
    data["links"] = [{"sender": "leader", "receiver": f, "delay_states": delay,
                      "delay_outputs": delay} for f in ("follower1", "follower2")]
    loaded = load_scenario(write(data))
    for mode in ("none", "velocity", "model"):
        record, flight, _, _ = fly(load_scenario(write(with_mode(data, mode))))
        design = flight.follower_designs["follower1"]
        _, error = formation_error_response(design, mode=mode, delay=delay,
                                            omega=np.array([w]), axis=1)
        last = record.time >= 90.0 - 2 * np.pi / w
        measured = np.abs(formation_error(record, "follower1")[last]).max(axis=0)
        np.testing.assert_allclose(measured, amplitude * np.abs(error[0]), rtol=0.03,
                                   atol=2e-4, err_msg=mode)
    assert loaded.scenario.design.compensation == "none"


def test_table1_compensated_reduces_the_final_error_tenfold(linear_fmu, tmp_path):
    dirs = [linear_fmu.parent]
    base = run_scenario(load_scenario(SCENARIOS / "paper-table1.toml", fmu_dirs=dirs),
                        out_dir=tmp_path / "none", figures=False).summary
    assert cli.main(["run", str(SCENARIOS / "paper-table1-compensated.toml"), "--out",
                     str(tmp_path / "best"), "--no-figures", "--no-progress",
                     "--fmu-dir", str(linear_fmu.parent)]) == 0
    best = json.loads((tmp_path / "best" / "summary.json").read_text())
    for f in ("follower1", "follower2"):
        ratio = base["followers"][f]["final_error_norm"] / best["followers"][f]["final_error_norm"]
        assert ratio >= 10.0, (f, ratio)
        assert best["followers"][f]["rms_after_settle"] < base["followers"][f]["rms_after_settle"]
        assert best["followers"][f]["compensation"] != "none"


@pytest.mark.parametrize(("patch", "message"), [
    (lambda d: d["vehicles"][0].update(compensation="model"),
     "vehicles[0].compensation: 'leader' is the leader"),
    (lambda d: d.setdefault("design", {}).update(compensation="smith"), "compensation"),
    (lambda d: d["simulation"].update(record=["follower1.leader_pred_x"]),
     "has no signal 'leader_pred_x'"),
])
def test_bad_compensation_keys_are_refused(linear_fmu, write, patch, message):
    from cosim_formation.errors import ScenarioError

    data = base_scenario(linear_fmu)
    patch(data)
    with pytest.raises(ScenarioError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_scenario(write(data))


def test_a_follower_may_override_the_design_mode(linear_fmu, write):
    data = with_mode(base_scenario(linear_fmu, stop_time=1.0), "velocity")
    data["vehicles"][2]["compensation"] = "model"
    data["simulation"]["record"] = ["follower1.leader_pred_y", "follower2.leader_pred_y"]
    record, flight, _, _ = fly(load_scenario(write(data)))
    assert record.get("follower2", "leader_pred_y").shape == record.time.shape
    assert flight.blocks["prediction_velocity"].followers == ("follower1",)
    assert flight.blocks["prediction_model"].followers == ("follower2",)
    assert [s.name for s in flight.channel.streams] == ["states", "outputs", "command"]


def test_the_compensated_table1_is_table1_with_a_compensation():
    import tomllib

    table1 = tomllib.loads((SCENARIOS / "paper-table1.toml").read_text())
    compensated = tomllib.loads((SCENARIOS / "paper-table1-compensated.toml").read_text())
    mode = compensated["design"].pop("compensation")
    assert mode in ("velocity", "model")
    if not compensated["design"]:
        compensated.pop("design")
    for data in (table1, compensated):
        data.pop("title")
        data.pop("description")
    assert compensated == table1
