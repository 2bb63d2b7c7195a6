"""Whole campaigns: on a Dask cluster and in process, resumed, with failing runs."""

import json

import numpy as np
import pytest
from campaign_files import child_processes, small_campaign

from cosim_formation.cli import main
from cosim_formation.sweep import load_campaign, run_campaign
from cosim_formation.sweep.report import FIGURES
from cosim_formation.sweep.store import read_table

#: columns that differ between two flights of the same run (wall-clock time)
TIMING = {"wall_time"}


def comparable(path):
    names, rows = read_table(path)
    keep = [n for n in names if n not in TIMING]
    return keep, [[row[n] for n in keep] for row in rows]


@pytest.mark.slow
def test_cluster_of_two_gives_the_table_of_runs_one_after_another(write_campaign, tmp_path,
                                                                  dask_client):
    loaded = load_campaign(write_campaign(small_campaign()))
    serial = run_campaign(loaded, out_dir=tmp_path / "serial", workers=0)
    parallel = run_campaign(loaded, out_dir=tmp_path / "dask", client=dask_client)
    assert serial.executed == parallel.executed == 8 and serial.complete
    names, rows = comparable(serial.table)
    assert comparable(parallel.table) == (names, rows)
    # every run flew, on both workers, and its values are the campaign's
    assert [r[names.index("status")] for r in rows] == ["ok"] * 8
    workers = {w for w in dask_client.run(lambda dask_worker: dask_worker.address).values()}
    assert len(workers) == 2
    assert sorted({(r[names.index("delay")], r[names.index("loss")]) for r in rows}) == [
        ("0.0", "0.0"), ("0.0", "0.6"), ("0.5", "0.0"), ("0.5", "0.6")]
    m1 = [float(r[names.index("m1")]) for r in rows]
    assert len(set(m1)) == 8 and all(0.6 <= m < 0.7 for m in m1)
    # the loss drawn in each run shows in the channel's counters
    lost = {r[names.index("loss")]: float(r[names.index("lost_fraction")]) for r in rows}
    assert lost["0.0"] == 0.0 and lost["0.6"] == pytest.approx(0.6, abs=0.1)


@pytest.mark.slow
def test_local_cluster_is_closed_after_the_campaign(write_campaign, tmp_path):
    loaded = load_campaign(write_campaign(small_campaign(runs=1)))
    before = child_processes()  # e.g. the workers of another test's cluster
    seen = []
    result = run_campaign(loaded, out_dir=tmp_path / "out", workers=2, report=False,
                          on_record=lambda _: seen.append(len(child_processes())))
    assert result.executed == 4 and result.complete
    assert min(seen) >= len(before) + 2  # its 2 worker processes ran ...
    assert child_processes() == before  # ... and are gone


@pytest.mark.slow
def test_resume_flies_only_the_missing_runs(write_campaign, tmp_path):
    loaded = load_campaign(write_campaign(small_campaign()))
    out = tmp_path / "out"
    flown = []
    first = run_campaign(loaded, out_dir=out, workers=0, max_runs=3, on_record=flown.append)
    assert (first.executed, first.skipped, len(first.records)) == (3, 0, 3)
    assert not first.complete
    saved = {p.name: p.read_bytes() for p in (out / "runs").iterdir()}
    assert len(saved) == 3
    second = run_campaign(loaded, out_dir=out, workers=0, on_record=flown.append)
    assert (second.executed, second.skipped) == (5, 3) and second.complete
    assert sorted(r["run"] for r in flown) == list(range(8))  # each run flown once
    for name, content in saved.items():  # the finished runs were not redone
        assert (out / "runs" / name).read_bytes() == content
    third = run_campaign(loaded, out_dir=out, workers=0, on_record=flown.append)
    assert (third.executed, third.skipped, len(flown)) == (0, 8, 8)
    reference = run_campaign(loaded, out_dir=tmp_path / "whole", workers=0)
    assert comparable(second.table) == comparable(reference.table)


@pytest.mark.slow
def test_interrupted_dask_campaign_resumes(write_campaign, tmp_path, dask_client):
    loaded = load_campaign(write_campaign(small_campaign()))
    out = tmp_path / "out"
    seen = []

    def interrupt(record):
        seen.append(record["run"])
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(loaded, out_dir=out, client=dask_client, on_record=interrupt)
    recorded = sorted(int(p.stem) for p in (out / "runs").glob("*.json"))
    assert recorded == sorted(seen)
    flown = []
    result = run_campaign(loaded, out_dir=out, client=dask_client, on_record=flown.append)
    assert sorted(r["run"] for r in flown) == sorted(set(range(8)) - set(recorded))
    assert (result.executed, result.skipped) == (5, 3)
    reference = run_campaign(loaded, out_dir=tmp_path / "whole", workers=0)
    assert comparable(result.table) == comparable(reference.table)


def test_other_campaign_in_the_same_folder_is_refused(write_campaign, tmp_path):
    from cosim_formation.errors import ScenarioError

    out = tmp_path / "out"
    run_campaign(load_campaign(write_campaign(small_campaign(runs=1))), out_dir=out,
                 workers=0, max_runs=1, report=False)
    other = load_campaign(write_campaign(small_campaign(runs=1, seed=99)))
    with pytest.raises(ScenarioError, match="holds the runs of another campaign"):
        run_campaign(other, out_dir=out, workers=0)


FAILING = {
    "title": "failing runs",
    "base": "base.toml",
    "parameters": [{"name": "m1", "key": "vehicles[follower1].mass", "kind": "grid",
                    # nominal; refused by the schema; 1/6400 of the design mass: the
                    # follower's vertical loop gain is 6400 times too large and diverges
                    "values": [0.64, -1.0, 1e-4, 0.7]}],
    "report": {"limit": 0.5},
}


@pytest.mark.parametrize("where", ["process", "dask"])
def test_failing_runs_are_recorded_and_the_others_complete(write_campaign, tmp_path, where,
                                                           request):
    loaded = load_campaign(write_campaign(FAILING))
    options = {"workers": 0} if where == "process" else \
        {"client": request.getfixturevalue("dask_client")}
    result = run_campaign(loaded, out_dir=tmp_path / "out", **options)
    by_run = {r["run"]: r for r in result.records}
    assert [by_run[i]["status"] for i in range(4)] == ["ok", "invalid", "failed", "ok"]
    assert "vehicles[1].mass" in by_run[1]["error"]
    assert "greater than or equal to" in by_run[1]["error"]
    assert "follower1" in by_run[2]["error"]
    assert by_run[2]["metrics"]["time_reached"] < 3.0  # stopped part way
    assert by_run[3]["metrics"]["time_reached"] == 3.0
    _names, rows = read_table(result.table)
    assert [row["status"] for row in rows] == ["ok", "invalid", "failed", "ok"]
    assert rows[1]["error"] == by_run[1]["error"] and rows[1]["max_error"] == ""
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["failure_rate"] == 0.5
    assert report["status"] == {"ok": 2, "invalid": 1, "failed": 1}


@pytest.mark.slow
def test_cli_writes_table_report_and_figures(write_campaign, tmp_path, capsys):
    path = write_campaign(small_campaign())
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "0",
                 "--no-progress"]) == 0
    assert "8 runs flown, 0 already recorded, 8 of 8" in capsys.readouterr().out
    for name in (*FIGURES, "report.md", "report.json", "runs.csv"):
        assert (out / name).stat().st_size > 0, name
    _names, rows = read_table(out / "runs.csv")
    report = json.loads((out / "report.json").read_text())
    # percentiles and rates against numpy over the table
    errors = np.array([float(r["max_error"]) for r in rows])
    p = report["percentiles"]["max_error"]
    assert [p["p5"], p["p50"], p["p95"], p["max"]] == pytest.approx(
        np.percentile(errors, [5, 50, 95, 100]), rel=1e-12)
    assert report["beyond_limit_rate"] == pytest.approx(np.mean(errors > 0.02))
    table = report["beyond_limit"]
    for row in rows:
        cell = (table["y"].index(f"{float(row['loss']):g}"),
                table["x"].index(f"{float(row['delay']):g}"))
        assert table["runs"][cell[0]][cell[1]] == 2  # runs per grid point
    total_beyond = sum(map(sum, table["beyond"]))
    assert total_beyond == int(np.sum(errors > 0.02))
    assert main(["sweep", str(path), "--out", str(out), "--workers", "0",
                 "--no-progress"]) == 0
    assert "0 runs flown, 8 already recorded" in capsys.readouterr().out
