"""Summary metrics and figures on records with known answers."""

from types import SimpleNamespace

import numpy as np
import pytest

from cosim_formation.metrics import FlightMetrics
from cosim_formation.report import FIGURES, FlightRecord, formation_error, summarize, write_figures
from role_signals import FOLLOWER_SIGNALS, LEADER_SIGNALS


def record(n=201, stop=20.0):
    t = np.linspace(0.0, stop, n)
    roles = {"leader": "leader", "f1": "follower"}
    signals = {f"leader.{s}": np.zeros(n) for s in LEADER_SIGNALS}
    signals |= {f"f1.{s}": np.zeros(n) for s in FOLLOWER_SIGNALS}
    signals["leader.x"] = t.copy()                    # leader moves along x at 1 m/s
    signals["f1.d_x"] = np.full(n, -1.0)
    # follower: desired -1 m behind, with an error of 0.3 m in y that decays after 10 s
    signals["f1.x"] = t - 1.0
    signals["f1.y"] = np.where(t < 10.0, 0.3, 0.3 * np.exp(-(t - 10.0)))
    for v in ("leader", "f1"):
        for a in "xyz":
            signals[f"{v}.plant_{a}"] = signals[f"{v}.{a}"]
    signals["f1.age_states"] = np.full(n, 0.5)
    signals["f1.age_outputs"] = np.linspace(0.0, 1.0, n)
    return FlightRecord(time=t, roles=roles, signals=signals)


def metrics_of(rec: FlightRecord, *, settle_time: float) -> dict:
    """The flight metrics of every row of a record (the plain loop's observer)."""
    names = list(rec.signals)
    master = SimpleNamespace(buffer=np.zeros(len(names)),
                             slots={n: (i, 1) for i, n in enumerate(names)})
    observer = FlightMetrics(leader=rec.leader, followers=rec.followers,
                             vehicles=rec.vehicles, ports={n: (n, None) for n in names},
                             settle_time=settle_time, step=float(rec.time[1] - rec.time[0]))
    observer.start(master, 0.0, len(rec) - 1)
    rows = np.column_stack([rec.signals[n] for n in names])
    for k, (t, row) in enumerate(zip(rec.time, rows, strict=True)):
        master.buffer[:] = row
        observer.step(k, float(t))
    return observer.result()


def test_formation_error_is_position_minus_leader_minus_separation():
    rec = record()
    e = formation_error(rec, "f1")
    np.testing.assert_allclose(e[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(e[:, 1], rec.get("f1", "y"))


def test_summary_statistics_after_settling():
    rec = record()
    s = summarize(rec, metrics=metrics_of(rec, settle_time=10.0), settle_time=10.0,
                  channel=None, wall_time=2.0, complete=True)
    f1 = s["followers"]["f1"]
    late = rec.time >= 10.0
    y = rec.get("f1", "y")[late]
    assert f1["rms_after_settle"] == pytest.approx(np.sqrt(np.mean(y ** 2)), rel=1e-9)
    assert f1["max_after_settle"] == pytest.approx(0.3)
    assert f1["final_error_norm"] == pytest.approx(0.3 * np.exp(-10.0), rel=1e-8)
    assert f1["age_states"] == {"mean": 0.5, "max": 0.5}
    assert f1["age_outputs"]["max"] == 1.0
    assert s["real_time_factor"] == pytest.approx(10.0)
    assert s["steps"] == 200 and s["complete"] is True
    # distance: sqrt(1 + y^2), smallest once y has decayed, at the end
    assert s["min_distance"]["pair"] == ["leader", "f1"]
    assert s["min_distance"]["distance"] == pytest.approx(np.hypot(1.0, 0.3 * np.exp(-10)))
    assert s["min_distance"]["time"] == 20.0


def test_run_ending_before_the_settle_time_has_no_statistics():
    rec = record()
    s = summarize(rec, metrics=metrics_of(rec, settle_time=50.0), settle_time=50.0,
                  channel=None, wall_time=1.0, complete=False, error="stopped")
    assert s["followers"]["f1"]["rms_after_settle"] is None
    assert s["complete"] is False and s["error"] == "stopped"


@pytest.mark.slow
def test_figures_are_pngs(tmp_path):
    paths = write_figures(record(), tmp_path, note="a note")
    assert [p.name for p in paths] == list(FIGURES)
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert p.stat().st_size > 10_000
