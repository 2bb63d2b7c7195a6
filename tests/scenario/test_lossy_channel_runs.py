"""Table 1 with packet loss: the channel's block path writes the exact path's files."""

import json
import tomllib
from pathlib import Path

import pytest

from cosim_formation.blocks.channel import lossy
from cosim_formation.loop import ENV as LOOP_ENV
from cosim_formation.scenario import run_scenario
from cosim_formation.scenario.loader import scenario_from_data
from cosim_formation.scenario.run import fly_run

TABLE1 = Path(__file__).resolve().parents[2] / "scenarios" / "paper-table1.toml"


@pytest.mark.parametrize("relay", ["newest", "shortest"])
def test_table1_with_loss_is_byte_identical_with_and_without_blocks(
        linear_fmu, tmp_path, monkeypatch, relay):
    monkeypatch.setenv(LOOP_ENV, "off")  # the Python channel (the compiled loop has its own)
    data = tomllib.loads(TABLE1.read_text(encoding="utf-8"))
    data["simulation"]["stop_time"] = 40.0  # past the link switch at 35 s
    data.setdefault("channel", {})["relay"] = relay
    for link in data["links"]:
        link["loss"] = 0.8
    for mode in ("on", "off"):
        monkeypatch.setenv(lossy.ENV, mode)
        loaded = scenario_from_data(data, path=TABLE1, source="lossy",
                                    fmu_dirs=[linear_fmu.parent])
        outcome = run_scenario(loaded, out_dir=tmp_path / mode, figures=False)
        assert outcome.complete
    flown = fly_run(loaded)  # the last loaded: blocks off
    assert flown.flight.channel.lossy_path is None
    monkeypatch.setenv(lossy.ENV, "on")
    flown = fly_run(scenario_from_data(data, path=TABLE1, source="lossy",
                                       fmu_dirs=[linear_fmu.parent]))
    assert flown.flight.channel.lossy_path.blocks > 3000 // lossy.MAX_BLOCK
    on, off = (tmp_path / m for m in ("on", "off"))
    assert (on / "timeseries.csv").read_bytes() == (off / "timeseries.csv").read_bytes()
    summaries = [json.loads((p / "summary.json").read_text()) for p in (on, off)]
    for s in summaries:
        s.pop("wall_time")
        s.pop("real_time_factor")
    assert summaries[0] == summaries[1]
    assert summaries[0]["links"]["links"]["leader->follower1"]["states"]["lost"] > 0
