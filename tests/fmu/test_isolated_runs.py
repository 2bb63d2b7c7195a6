"""Scenario runs and campaigns on a plant FMU of another tool, in host processes.

Hover2 (tests/fmu/models/hover2.c) is the paper's eq. (2) as a hand-written FMU: not built
by this package, so its instances run in host processes by default. Its ``fault`` and
``fault_at`` parameters make follower1's plant crash or hang part way: the run is then a
failed run (exit 1) with its files written up to the crash, and a campaign records it as
failed and goes on. The in-process run of the same scenario is the reference.
"""

import json
import os
from pathlib import Path

import pytest

from cosim_formation import cli
from cosim_formation.sweep.campaign import load_campaign
from cosim_formation.sweep.execute import run_campaign


def _toml(data: dict) -> str:
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int | float):
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return "{" + ", ".join(f"{json.dumps(k)} = {value(x)}" for k, x in v.items()) + "}"

    return "".join(f"{json.dumps(k)} = {value(v)}\n" for k, v in data.items())


def _scenario(plant: Path, *, follower1: dict | None = None, **simulation) -> dict:
    vehicle = {"role": "follower", "plant": str(plant), "mass": 0.64}
    return {
        "vehicles": [
            {**vehicle, "name": "leader", "role": "leader", "position": [0.1, 0.1, 0.1]},
            {**vehicle, "name": "follower1", "position": [0.0, 0.02, 0.03],
             **(follower1 or {})},
        ],
        "command": {"x": [{"kind": "step", "value": 0.4}], "z": [{"kind": "step",
                                                                  "value": 0.4}]},
        "formation": {"separation": {"follower1": [-0.1, -0.15, -0.05]}},
        "links": [{"sender": "leader", "receiver": "follower1", "delay_states": 0.1,
                   "delay_outputs": 0.1}],
        "simulation": {"step": 0.01, "stop_time": 2.0, **simulation},
        "report": {"settle_time": 0.5},
    }


def _write(tmp_path: Path, data: dict, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(_toml(data), encoding="utf-8")
    return path


def test_a_foreign_plant_flies_in_its_host_the_same_bits_as_in_process(c_fmus, tmp_path,
                                                                       capsys):
    path = _write(tmp_path, _scenario(c_fmus["Hover2"]))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "isolated"),
                     "--no-figures"]) == 0
    assert cli.main(["run", str(path), "--out", str(tmp_path / "inside"), "--no-figures",
                     "--isolation", "none"]) == 0
    capsys.readouterr()
    mine, theirs = (tmp_path / "isolated" / "timeseries.csv"), (tmp_path / "inside" /
                                                               "timeseries.csv")
    assert mine.read_bytes() == theirs.read_bytes()
    blocks = json.loads((tmp_path / "isolated" / "summary.json").read_text())[
        "provenance"]["blocks"]
    for vehicle in ("leader", "follower1"):
        plant = blocks[f"{vehicle}__plant"]
        assert plant["isolation"] == "process" and plant["call_timeout"] == 60.0
        assert plant["path"] == "compiled" and plant["form"] == "FMI 2.0 functions"
    inside = json.loads((tmp_path / "inside" / "summary.json").read_text())["provenance"]
    assert inside["blocks"]["leader__plant"]["isolation"] == "none"


@pytest.mark.parametrize(("fault", "words"), [
    (1, "crashed in fmi2DoStep at t = 1.2 s: its host process was killed by signal 11 "
        "(SIGSEGV"),
    (3, "did not return from fmi2DoStep within 0.5 s (call_timeout) at t = 1.2 s: its host "
        "process was killed"),
])
def test_a_plant_that_crashes_or_hangs_fails_the_run_and_its_files_are_written(
        c_fmus, tmp_path, fault, words, capsys):
    """In this very process: the plant crashes in its host, not here."""
    scenario = _scenario(c_fmus["Hover2"], follower1={
        "parameters": {"fault": fault, "fault_at": 1.2}, "call_timeout": 0.5})
    path = _write(tmp_path, scenario)
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-figures",
                     "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    message = err.strip().splitlines()
    assert "run failed" in message[-2] and "block 'follower1__plant'" in message[-2]
    assert f"the FMU Hover2.fmu {words}" in message[-2]
    assert "(summary.json says complete: false)" in message[-1]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["time_reached"] == pytest.approx(1.2)
    assert words in summary["error"]
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert len(rows) == 1 + 121 and rows[-1].startswith("1.2")  # t = 0 .. 1.2 s


def test_a_time_limit_on_a_plant_in_this_process_is_refused(c_fmus, plant_fmus, tmp_path,
                                                            capsys):
    bad = _scenario(c_fmus["Hover2"], follower1={"isolation": "none", "call_timeout": 1.0})
    assert cli.main(["run", str(_write(tmp_path, bad)), "--out", str(tmp_path / "a")]) == 2
    assert "call_timeout cannot be enforced for a plant that runs in this process" in \
        capsys.readouterr().err
    ours = _scenario(plant_fmus["LinearHover"], follower1={"call_timeout": 1.0})
    assert cli.main(["run", str(_write(tmp_path, ours, "o.toml")), "--out",
                     str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "vehicles[1].call_timeout: the plant runs in this process (built by " \
           "cosim-formation" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_campaign_records_crashes_and_hangs_as_failed_and_goes_on(c_fmus, tmp_path):
    from dask.distributed import Client, LocalCluster

    base = _scenario(c_fmus["Hover2"], call_timeout=0.5, stop_time=1.0)
    _write(tmp_path, base, "base.toml")
    campaign = {"title": "faults", "base": "base.toml", "report": {"limit": 0.5},
                "parameters": [{"name": "fault", "kind": "grid", "values": [0, 1, 3, 4, 0],
                                "key": "vehicles[follower1].parameters.fault"},
                               {"name": "at", "kind": "grid", "values": [0.5],
                                "key": "vehicles[follower1].parameters.fault_at"}]}
    loaded = load_campaign(_write(tmp_path, campaign, "campaign.toml"))
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                           dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"})
    try:
        with Client(cluster) as client:
            before = client.run(os.getpid)
            result = run_campaign(loaded, out_dir=tmp_path / "out", client=client,
                                  report=False)
            after = client.run(os.getpid)
    finally:
        cluster.close()
    assert before == after  # the same worker process flew every run: none was lost
    status = {r["run"]: r for r in result.records}
    assert [status[i]["status"] for i in range(5)] == ["ok", "failed", "failed", "failed", "ok"]
    assert "killed by signal 11 (SIGSEGV" in status[1]["error"]
    assert "within 0.5 s (call_timeout)" in status[2]["error"]
    assert "exit status 3" in status[3]["error"]
    assert status[1]["metrics"]["time_reached"] == pytest.approx(0.5)
    # started again: nothing is flown, unless the failed runs are asked for
    again = run_campaign(loaded, out_dir=tmp_path / "out", workers=0, report=False)
    assert (again.executed, again.skipped) == (0, 5)
    retried = run_campaign(loaded, out_dir=tmp_path / "out", workers=0, report=False,
                           retry_failed=True)
    assert (retried.executed, retried.skipped) == (3, 2)
    assert [r["status"] for r in retried.records] == ["ok", "failed", "failed", "failed", "ok"]
