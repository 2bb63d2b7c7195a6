"""A campaign's runs are reused: --max-runs spreads over the grid, --fly N flies one run
again with its figures, every axis has its unit."""

from __future__ import annotations

import json

import pytest
from campaign_files import small_campaign

from cosim_formation import cli
from cosim_formation.errors import ScenarioError
from cosim_formation.sweep.campaign import load_campaign
from cosim_formation.sweep.sampling import point_order, run_order
from cosim_formation.sweep.store import RunStore


def test_max_runs_spreads_over_the_grid(write_campaign, tmp_path, capsys):
    """sweep --max-runs 3 flew three repeats of the first grid point: one cell."""
    path = write_campaign(small_campaign(runs=3, parameters=[
        {"name": "delay", "key": ["links[*].delay_states", "links[*].delay_outputs"],
         "kind": "grid", "values": [0.0, 0.25, 0.5]},
        {"name": "loss", "key": "links[*].loss", "kind": "grid", "values": [0.0, 0.3, 0.6]}]))
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "0", "--no-progress",
                     "--max-runs", "3"]) == 0
    runs = [json.loads(p.read_text()) for p in (out / "runs").glob("*.json")]
    cells = {(r["parameters"]["delay"], r["parameters"]["loss"]) for r in runs}
    assert len(runs) == 3 and len(cells) == 3
    # the grid's corners: both ends of either axis
    assert {d for d, _ in cells} == {0.0, 0.5} and {w for _, w in cells} == {0.0, 0.6}
    report = json.loads((out / "report.json").read_text())
    assert report["units"] == {"delay": "s", "loss": "-", "max_error": "m"}
    assert report["beyond_limit"]["x_name"] == "delay [s]"
    assert report["beyond_limit"]["y_name"] == "loss [-]"
    assert "delay [s]" in (out / "report.md").read_text()


def test_run_order_puts_each_repeat_after_all_points(write_campaign):
    assert sorted(point_order([4, 3])) == list(range(12))
    assert point_order([5]) == [0, 4, 2, 1, 3]
    assert sorted(point_order([70, 70])) == list(range(4900))  # bit-reversed beyond 4096
    loaded = load_campaign(write_campaign(small_campaign()))
    order = run_order(loaded.campaign)
    assert sorted(order) == list(range(loaded.campaign.total_runs))
    assert {i % 2 for i in order[:4]} == {0}  # the first repetition of the 4 points first


def test_fly_n_flies_one_run_again_with_its_figures(write_campaign, tmp_path, capsys):
    """A sweep's run N could not be flown again with its figures."""
    path = write_campaign(small_campaign(parameters=[
        {"name": "m1", "key": "vehicles[follower1].mass", "kind": "uniform", "low": 0.6,
         "high": 0.7, "unit": "kg"}], report={}))
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "0",
                     "--no-progress"]) == 0
    recorded = json.loads((out / "runs" / "000001.json").read_text())
    assert cli.main(["sweep", str(path), "--out", str(out), "--fly", "1",
                     "--no-progress"]) == 0
    folder = out / "run-000001"
    assert "m1 = " in capsys.readouterr().out
    assert {"report.html", "positions.png", "scenario.toml", "timeseries.csv"} <= \
        {p.name for p in folder.iterdir()}
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["provenance"]["overrides"]["parameter m1"] == recorded["parameters"]["m1"]
    ours = max(f["max_after_settle"] for f in summary["followers"].values())
    assert ours == recorded["metrics"]["max_error"]  # the same run
    assert cli.main(["sweep", str(path), "--out", str(out), "--fly", "9"]) == 2
    assert "has runs 0 to 1" in capsys.readouterr().err
    fresh = tmp_path / "fresh"  # a run flown again first: the campaign still goes there
    (fresh / "run-000000").mkdir(parents=True)
    RunStore(fresh, fingerprint="f", source="c")
    assert (fresh / "campaign.json").is_file()
    other = tmp_path / "other"
    (other / "run-000000").mkdir(parents=True)
    (other / "mine.csv").write_text("x\n")
    with pytest.raises(ScenarioError, match=r"not a campaign's runs \(mine.csv"):
        RunStore(other, fingerprint="g", source="c")
