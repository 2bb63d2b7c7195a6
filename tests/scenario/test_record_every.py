"""``[simulation] record_every``: a decimated record is every N-th row of the full one, and
the summary's numbers, from every step, do not change with it."""

import copy

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation.errors import ScenarioError
from cosim_formation.policy import ExecutionPolicy
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.run import run_scenario


def test_every_nth_row_is_recorded(linear_fmu, write):
    data = base_scenario(linear_fmu, stop_time=6.0)
    full, _, _, error = fly(load_scenario(write(data)))
    assert error is None
    data = copy.deepcopy(data)
    data["simulation"]["record_every"] = 7
    sparse, _, _, _ = fly(load_scenario(write(data, "sparse.toml")))
    np.testing.assert_array_equal(sparse.time, full.time[::7])
    for name, values in full.signals.items():
        np.testing.assert_array_equal(sparse.signals[name], values[::7], err_msg=name)


#: the summary's numbers from the flight metrics
METRICS = ("followers", "min_distance", "relay_takeover", "time_reached", "steps")


def crossing(plant) -> dict:
    """The followers cross (closest at t = 0.68 s) and follower1's leader link is down
    from 2 s to 4 s, with a relay through follower2 (takes over at 2.25 s)."""
    data = base_scenario(plant, stop_time=6.0)
    data["vehicles"][1]["position"] = [-0.05, -0.1, 0.05]
    data["vehicles"][2]["position"] = [-0.1, -0.15, 0.0]
    data["links"][0]["down"] = [{"start": 2.0, "end": 4.0}]
    data["links"].append({"sender": "follower2", "receiver": "follower1",
                          "delay_states": 0.05, "delay_outputs": 0.05})
    return data


@pytest.mark.parametrize("engine", ["compiled", "plain"])
def test_the_summary_is_the_same_whatever_is_recorded(linear_fmu, write, tmp_path, engine):
    summaries = []
    for every, record in ((1, None), (10, None), (10, ["leader.x"])):
        data = crossing(linear_fmu)
        data["simulation"].update(record_every=every, record=record)
        outcome = run_scenario(load_scenario(write(data, f"r{every}.toml")),
                               out_dir=tmp_path / f"r{every}{record}", figures=False,
                               policy=ExecutionPolicy(engine=engine))
        assert outcome.complete, outcome.error
        summaries.append({k: outcome.summary[k] for k in METRICS})
    assert summaries[1] == summaries[0]
    assert summaries[2] == summaries[0]
    closest, relay = summaries[0]["min_distance"], summaries[0]["relay_takeover"]
    assert closest["pair"] == ["follower1", "follower2"]
    assert round(closest["time"] / 0.01) % 10 != 0, "closest at a step that is recorded"
    assert [r["follower"] for r in relay] == ["follower1"]
    assert round(relay[0]["time"] / 0.01) % 10 != 0, "relay at a step that is recorded"


def test_the_compiled_loop_and_the_plain_loop_give_the_same_metrics(linear_fmu, write,
                                                                     tmp_path):
    out = {}
    for engine in ("compiled", "plain"):
        outcome = run_scenario(load_scenario(write(crossing(linear_fmu))),
                               out_dir=tmp_path / engine, figures=False,
                               policy=ExecutionPolicy(engine=engine))
        out[engine] = outcome.summary
        assert outcome.summary["provenance"]["engine"]["ran"] == engine
    plain, compiled = out["plain"], out["compiled"]
    assert compiled["min_distance"] == plain["min_distance"]
    assert compiled["relay_takeover"] == plain["relay_takeover"]
    for f, m in plain["followers"].items():
        for key in ("rms_after_settle", "max_after_settle", "final_error_norm"):
            assert compiled["followers"][f][key] == pytest.approx(m[key], rel=1e-9), key


@pytest.mark.parametrize("value", [0, -3, 2.5, True])
def test_record_every_must_be_a_whole_number_of_steps(linear_fmu, write, value):
    data = base_scenario(linear_fmu, stop_time=1.0)
    data["simulation"]["record_every"] = value
    with pytest.raises(ScenarioError, match="record_every"):
        load_scenario(write(data))


def test_report_redraws_the_events_of_every_step(linear_fmu, write, tmp_path, monkeypatch):
    """`report RESULTS` of a decimated run draws the relay's instant the run found, an
    instant no recorded row holds, not one from the time series."""
    import cosim_formation.report.figures as figures
    from cosim_formation import cli

    drawn: list[list] = []
    real = figures.write_figures

    def spy(record, out, **options):
        drawn.append(options["events"])
        return real(record, out, **options)

    monkeypatch.setattr(figures, "write_figures", spy)
    data = crossing(linear_fmu)
    data["simulation"]["record_every"] = 10
    out = tmp_path / "out"
    assert cli.main(["run", str(write(data)), "--no-progress", "--out", str(out)]) == 0
    summary = (out / "summary.json").read_bytes()
    assert cli.main(["report", str(out)]) == 0
    assert (out / "summary.json").read_bytes() == summary
    assert len(drawn) == 2 and drawn[1] == drawn[0]
    relay = [e for e in drawn[0] if e.kind == "relay takes over"]
    assert len(relay) == 1 and round(relay[0].start / 0.01) % 10 != 0
