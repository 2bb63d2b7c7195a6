"""The fidelity study: one scenario on LinearHover, Nonlinear and HighFidelity."""

import json
import zipfile

import numpy as np
from scenario_files import base_scenario

from cosim_formation import cli

PLANTS = ("LinearHover", "Nonlinear", "HighFidelity")
VEHICLES = ("leader", "follower1", "follower2")


def read_csv(path):
    return np.genfromtxt(path, delimiter=",", names=True)


def plant_position(table, vehicle):
    return np.column_stack([table[f"{vehicle}plant_{a}"] for a in "xyz"])


def test_fidelity_study_writes_runs_summary_and_figure(plant_fmus, write, tmp_path, capsys):
    data = base_scenario(plant_fmus["LinearHover"], stop_time=4.0)
    data["report"] = {"settle_time": 1.0}
    out = tmp_path / "study"
    status = cli.main(["fidelity", str(write(data)), "--out", str(out), "--no-progress",
                       "--fmu-dir", str(plant_fmus["LinearHover"].parent)])
    assert status == 0
    assert "HighFidelity - Nonlinear: largest position difference" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["plants"]) == list(PLANTS)
    assert summary["reference"] == "Nonlinear" and summary["design"] == "paper"
    assert (out / "fidelity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    tables = {p: read_csv(out / p / "timeseries.csv") for p in PLANTS}
    for p in PLANTS:
        run = json.loads((out / p / "summary.json").read_text())
        assert run["complete"] and summary["plants"][p]["complete"]
        assert summary["plants"][p]["fmu"].endswith(f"{p}.fmu")
        for f in ("follower1", "follower2"):
            assert summary["plants"][p]["followers"][f]["rms_after_settle"] == \
                run["followers"][f]["rms_after_settle"]
    # every pair's largest position difference, recomputed from the CSVs
    for a, b in (("LinearHover", "Nonlinear"), ("LinearHover", "HighFidelity"),
                 ("Nonlinear", "HighFidelity")):
        pair = summary["differences"][f"{b} - {a}"]["position"]
        for v in VEHICLES:
            norm = np.linalg.norm(plant_position(tables[b], v) - plant_position(tables[a], v),
                                  axis=1)
            assert pair[v]["max"] == np.float64(f"{norm.max():.10g}")
            assert pair[v]["time"] == tables[a]["time"][np.argmax(norm)]
    diff = summary["differences"]
    # eq. (2) is the hover linearisation of Nonlinear: near hover the two stay close,
    # HighFidelity (motor lag, drag, rotation) departs further. What eq. (2) leaves out
    # is second order (thrust change times tilt): about 1 mm in these 4 s, where the
    # per-axis leader's z step (90 % in 4.9 s) overlaps the x and y tilts.
    for v in VEHICLES:
        small = diff["Nonlinear - LinearHover"]["position"][v]["max"]
        large = diff["HighFidelity - Nonlinear"]["position"][v]["max"]
        assert 0 < small < 2e-3 and large > 3 * small, (v, small, large)


def test_fidelity_refuses_a_plant_before_any_run(plant_fmus, write, tmp_path, capsys):
    bad = tmp_path / "NoU1.fmu"
    with zipfile.ZipFile(plant_fmus["LinearHover"]) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'name="u1"', b'name="thrust"')
            zout.writestr(item, data)
    out = tmp_path / "study"
    status = cli.main(["fidelity", str(write(base_scenario(plant_fmus["LinearHover"]))),
                       "--out", str(out), "--no-progress",
                       "--plant", f"ours={plant_fmus['LinearHover']}", "--plant", f"bad={bad}"])
    assert status == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert "missing input 'u1'" in err and str(bad) in err
