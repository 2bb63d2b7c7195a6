"""Flying scenarios: integral action, Table 1's perturbations, reproducibility, failures, CLI."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.atomic import MARKER
from cosim_formation.report import FIGURES, formation_error
from cosim_formation.scenario import load_scenario, run_scenario
from cosim_formation.scenario.flying import fly

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def at(record, t):
    return int(np.argmin(np.abs(record.time - t)))


def test_step_commands_formation_error_goes_to_zero(linear_fmu, write):
    """Constant input disturbances and delays: only integral action removes the error."""
    data = base_scenario(linear_fmu, stop_time=80.0)
    data["command"]["y"] = [{"kind": "step", "value": 0.3, "start": 5.0}]
    data["disturbances"] = {"input": [
        {"vehicle": "follower1", "value": [0.05, 0.02, -0.02, 0.03], "start": 10.0},
        {"vehicle": "follower2", "value": [-0.04, 0.01, 0.03, -0.02], "start": 10.0}]}
    record, _, _, error = fly(load_scenario(write(data)))
    assert error is None
    for f in ("follower1", "follower2"):
        e = np.linalg.norm(formation_error(record, f), axis=1)
        assert e[at(record, 12.0)] > 1e-3          # the disturbance did push
        assert e[-1] < 1e-5, (f, e[-1])
        # the integrator holds what rejects the disturbance
        assert np.abs(record.stack(f, ("e_x", "e_y", "e_z"))[-1]).max() > 1e-4


@pytest.mark.slow
def test_table1_perturbations_followers_return_to_their_separations(linear_fmu, tmp_path):
    loaded = load_scenario(SCENARIOS / "paper-table1.toml", fmu_dirs=[linear_fmu.parent])
    outcome = run_scenario(loaded, out_dir=tmp_path / "out")
    record = outcome.record
    assert outcome.complete and len(record) == 10001
    leader = record.positions("leader")
    for f, lag in (("follower1", 3.0), ("follower2", 1.0)):
        # the follower tracks the leader's data as received: `lag` s old on the y ramp
        error = formation_error(record, f)
        age = record.get(f, "age_outputs")
        assert age[-1] == pytest.approx(lag)
        for t in (29.9, 39.9, 49.9, 59.9, 69.9, 100.0):
            lag_t = 1.0 if f == "follower1" and t < 39.0 else lag
            k = at(record, t)
            back = at(record, t - lag_t)
            expected = leader[back] - leader[k]    # how far behind the delayed data is
            np.testing.assert_allclose(error[k], expected, atol=2e-3, err_msg=f"{f} t={t}")
        # each disturbance moved it away first
        assert np.abs(error).max() > 0.05
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["complete"] is True
    assert summary["links"]["links"]["leader->follower1"]["states"]["down"] > 0
    assert summary["links"]["receivers"]["follower1<-leader"]["states"]["relayed_steps"] > 0
    for f in ("follower1", "follower2"):
        final, band = committed_final_error(f)
        assert summary["followers"][f]["final_error_norm"] == pytest.approx(final, rel=0,
                                                                            abs=band)


def committed_final_error(follower):
    """|p_F - p_L - d| at 100 s from the committed Table 1 end state, and its band (m).

    Each of the six positions may move by the end-state band of tests/reference/bands.json
    (d is exact), so the norm of the three differences by at most 2 sqrt(3) times it; the
    summary rounds to 10 significant digits: half a unit of the tenth more.
    """
    reference = Path(__file__).resolve().parents[1] / "reference"
    end = json.loads((reference / "table1_end_state.json").read_text(encoding="utf-8"))
    bands = json.loads((reference / "bands.json").read_text(encoding="utf-8"))
    error = [end[f"{follower}.{a}"] - end[f"leader.{a}"] - end[f"{follower}.d_{a}"]
             for a in "xyz"]
    final = float(np.linalg.norm(error))
    rounding = 0.5 * 10.0 ** (np.floor(np.log10(final)) - 9)
    return final, 2 * np.sqrt(3) * bands["end_state"]["band"] + rounding


def test_same_scenario_and_seed_give_byte_identical_timeseries(linear_fmu, write, tmp_path):
    data = base_scenario(linear_fmu, stop_time=3.0)
    data["links"][0]["loss"] = 0.4
    data["links"].append({"sender": "follower2", "receiver": "follower1", "delay_states": 0.2,
                          "loss": 0.3, "rate": 50.0})
    path = write(data)
    outs = []
    for run in range(2):
        outcome = run_scenario(load_scenario(path), out_dir=tmp_path / f"run{run}",
                               figures=False)
        assert outcome.complete
        outs.append((tmp_path / f"run{run}" / "timeseries.csv").read_bytes())
    assert outs[0] == outs[1]
    data["simulation"]["seed"] = 4
    run_scenario(load_scenario(write(data)), out_dir=tmp_path / "other", figures=False)
    assert (tmp_path / "other" / "timeseries.csv").read_bytes() != outs[0]


@pytest.mark.slow
def test_run_writes_timeseries_summary_and_figures(linear_fmu, write, tmp_path, capsys):
    data = base_scenario(linear_fmu, stop_time=1.0)
    data["simulation"]["record"] = ["leader.x", "follower1.y", "follower1.age_states"]
    out = tmp_path / "out"
    assert cli.main(["run", str(write(data)), "--out", str(out), "--no-progress"]) == 0
    assert "results in" in capsys.readouterr().out
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["timeseries.csv", "summary.json", "report.html", "scenario.toml",
                            MARKER, *FIGURES])
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header == "time,leader.x,follower1.y,follower1.age_states"
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert table.shape == (101, 4)
    np.testing.assert_allclose(table[:, 0], np.arange(101) * 0.01, atol=1e-12)
    assert table[0, 1] == 0.1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is True and summary["steps"] == 100
    assert summary["real_time_factor"] > 0
    assert set(summary["followers"]) == {"follower1", "follower2"}
    assert summary["min_distance"]["pair"] == ["follower1", "follower2"]
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_a_run_that_fails_part_way_keeps_its_results_marked_incomplete(
        plant_fmus, write, tmp_path, capsys):
    data = base_scenario(plant_fmus["Nonlinear"], stop_time=2.0)
    data["disturbances"] = {"input": [{"vehicle": "follower2", "value": [1e12, 0, 0, 0],
                                       "start": 0.5}]}
    out = tmp_path / "out"
    code = cli.main(["run", str(write(data)), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 1  # the input was valid; the run failed part way
    assert "the run stopped at t = " in err and "complete: false" in err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert summary["error"]
    assert 0.45 <= summary["time_reached"] < 2.0
    assert "follower2.u1 = 1e+12" in summary["error"]  # the flight envelope stopped it
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert 45 <= len(rows) - 1 < 200
    assert (out / "positions.png").exists()


def test_relay_policy_none_keeps_the_stale_sample(linear_fmu, write):
    data = base_scenario(linear_fmu, stop_time=4.0)
    data["links"][0]["down"] = [{"start": 1.0}]
    data["links"].append({"sender": "follower2", "receiver": "follower1",
                          "delay_states": 0.2, "delay_outputs": 0.2})
    newest, _, _, _ = fly(load_scenario(write(data)))
    data = copy.deepcopy(data)
    data["channel"] = {"relay": "none"}
    stale, _, _, _ = fly(load_scenario(write(data)))
    k = at(newest, 4.0)
    assert newest.get("follower1", "age_states")[k] == pytest.approx(0.3)  # 0.1 + 0.2 s
    # the last direct sample arrived at 0.99 s (nothing arrives from 1 s on), sent at 0.69 s
    assert stale.get("follower1", "age_states")[k] == pytest.approx(4.0 - 0.69)
