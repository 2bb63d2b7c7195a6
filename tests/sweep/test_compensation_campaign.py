"""The delay-loss campaigns per compensation mode: the files load, a short version flies."""

from pathlib import Path

import pytest

from cosim_formation.sweep import load_campaign, run_campaign

CAMPAIGNS = Path(__file__).resolve().parents[2] / "scenarios" / "campaigns"


@pytest.mark.parametrize("mode", ["none", "velocity", "model"])
def test_the_campaign_files_differ_only_in_the_mode(mode):
    loaded = load_campaign(CAMPAIGNS / f"delay-loss-compensation-{mode}.toml")
    campaign = loaded.campaign
    assert campaign.set["design.compensation"] == mode
    delay = next(p for p in campaign.parameters if p.name == "delay")
    assert max(delay.values) == 8.0
    reference = load_campaign(CAMPAIGNS / "delay-loss-compensation-none.toml").campaign
    assert [p.model_dump() for p in campaign.parameters] == \
        [p.model_dump() for p in reference.parameters]
    assert {k: v for k, v in campaign.set.items() if k != "design.compensation"} == \
        {k: v for k, v in reference.set.items() if k != "design.compensation"}


def test_a_short_campaign_per_mode(write_campaign, tmp_path):
    """3 s of delay on every link, 60 % loss: only the compensated followers stay within."""
    worst = {}
    for mode in ("none", "model"):
        path = write_campaign({
            "base": "base.toml", "runs": 2, "seed": 5,
            "set": {"design.compensation": mode, "simulation.stop_time": 12.0,
                    "report.settle_time": 6.0},
            "parameters": [
                {"name": "delay", "key": ["links[*].delay_states", "links[*].delay_outputs"],
                 "kind": "grid", "values": [3.0]},
                {"name": "loss", "key": "links[*].loss", "kind": "grid", "values": [0.6]}],
            "report": {"metric": "max_error", "limit": 0.05, "x": "delay", "y": "loss"},
        }, name=f"{mode}.toml")
        result = run_campaign(load_campaign(path), out_dir=tmp_path / mode, workers=0)
        assert [r["status"] for r in result.records] == ["ok", "ok"]
        worst[mode] = max(r["metrics"]["max_error"] for r in result.records)
    # the base ramps at 5 cm/s: 3 s old data lags by 15 cm, relayed data by more
    assert worst["none"] > 0.1
    assert worst["model"] < 0.01
