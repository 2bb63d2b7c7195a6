"""Summary metrics of a formation flight (the content of summary.json).

- per follower, the formation error ``e = p_F - p_L - d`` (measured positions, the
  desired separation in force, m): RMS and maximum of ``|e|`` from the settle time on,
  and the final error (vector and norm);
- the minimum distance between any two vehicles over the run, with the pair and time;
- the age of the leader's data each follower used (mean and maximum, s) and the
  channel's counters;
- wall time, real-time factor (simulated time / wall time), ``complete``.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from cosim_formation.report.record import FlightRecord


def formation_error(record: FlightRecord, follower: str) -> np.ndarray:
    """``p_F - p_L - d`` of a follower, shape (n, 3), m."""
    return (record.positions(follower) - record.positions(record.leader)
            - record.separations(follower))


def _round(value: float) -> float | None:
    return float(f"{value:.10g}") if math.isfinite(value) else None


def follower_metrics(record: FlightRecord, follower: str, *, settle_time: float
                     ) -> dict[str, Any]:
    """Formation-error statistics of one follower.

    Parameters
    ----------
    record : FlightRecord
        The run.
    follower : str
        Follower name.
    settle_time : float
        Statistics start at this time, s.

    Returns
    -------
    dict
        ``rms_after_settle``, ``max_after_settle`` (m; None when the run ended before the
        settle time), ``final_error`` ([x, y, z], m), ``final_error_norm`` (m).

    """
    error = formation_error(record, follower)
    norm = np.linalg.norm(error, axis=1)
    late = record.time >= settle_time - 1e-9
    rms = float(np.sqrt(np.mean(norm[late] ** 2))) if late.any() else math.nan
    peak = float(norm[late].max()) if late.any() else math.nan
    final = error[-1] if len(error) else np.full(3, math.nan)
    out: dict[str, Any] = {
        "rms_after_settle": _round(rms),
        "max_after_settle": _round(peak),
        "final_error": [_round(float(v)) for v in final],
        "final_error_norm": _round(float(np.linalg.norm(final))),
    }
    for kind in ("states", "outputs"):
        age = record.get(follower, f"age_{kind}")
        out[f"age_{kind}"] = {"mean": _round(float(age.mean())) if len(age) else None,
                              "max": _round(float(age.max())) if len(age) else None}
    return out


def min_distance(record: FlightRecord) -> dict[str, Any] | None:
    """Smallest distance between any two vehicles over the run (m), the pair, the time."""
    best: dict[str, Any] | None = None
    for a, b in itertools.combinations(record.vehicles, 2):
        distance = np.linalg.norm(record.positions(a) - record.positions(b), axis=1)
        if not len(distance):
            continue
        k = int(np.argmin(distance))
        if best is None or distance[k] < best["distance"]:
            best = {"distance": float(distance[k]), "pair": [a, b],
                    "time": float(record.time[k])}
    if best is not None:
        best["distance"] = _round(best["distance"])
        best["time"] = _round(best["time"])
    return best


def summarize(record: FlightRecord, *, settle_time: float, channel: dict[str, Any] | None,
              wall_time: float, complete: bool, error: str | None = None,
              scenario: str = "", stop_time: float | None = None,
              steps: int | None = None) -> dict[str, Any]:
    """Build the summary of a run (JSON-ready).

    Parameters
    ----------
    record : FlightRecord
        The recorded signals (possibly up to a failure).
    settle_time : float
        Start of the formation-error statistics, s.
    channel : dict or None
        The channel's counters (:meth:`~cosim_formation.blocks.Channel.statistics`).
    wall_time : float
        Wall-clock time of the run, s.
    complete : bool
        False when the run stopped part way.
    error : str, optional
        Why it stopped.
    scenario : str
        Path of the scenario file.
    stop_time : float, optional
        The scenario's stop time, s.
    steps : int, optional
        Steps flown (``steps``); the recorded rows less one when omitted. The number of
        recorded rows is ``recorded_rows``.

    Returns
    -------
    dict

    """
    simulated = float(record.time[-1] - record.time[0]) if len(record) > 1 else 0.0
    return {
        "scenario": scenario,
        "complete": bool(complete),
        "error": error,
        "stop_time": stop_time,
        "time_reached": _round(float(record.time[-1])) if len(record) else None,
        "steps": max(len(record) - 1, 0) if steps is None else int(steps),
        "recorded_rows": len(record),
        "wall_time": _round(wall_time),
        "real_time_factor": _round(simulated / wall_time) if wall_time > 0 else None,
        "settle_time": settle_time,
        "followers": {f: follower_metrics(record, f, settle_time=settle_time)
                      for f in record.followers},
        "min_distance": min_distance(record),
        "links": channel,
    }


def missing_metrics(summary: dict[str, Any]) -> list[str]:
    """The follower metrics of ``summary`` that are None (not finite), as ``follower.key``."""
    missing = []
    for follower, metrics in summary["followers"].items():
        for key in ("rms_after_settle", "max_after_settle", "final_error_norm"):
            if metrics[key] is None:
                missing.append(f"{follower}.{key}")
        missing += [f"{follower}.final_error[{i}]"
                    for i, v in enumerate(metrics["final_error"]) if v is None]
    return missing
