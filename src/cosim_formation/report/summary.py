"""Summary metrics of a formation flight (the content of summary.json).

The flight metrics come from every step flown, whatever was recorded
(:class:`~cosim_formation.metrics.FlightMetrics`):

- per follower, the formation error ``e = p_F - p_L - d`` (measured positions, the
  desired separation in force, m): RMS and maximum of ``|e|`` from the settle time on,
  and the final error (vector and norm); the age of the leader's data it used (mean and
  maximum, s);
- the closest approach of two vehicles (true positions), with the pair and time;
- when the relay took over in each down window of a link from the leader;

beside them the channel's counters, wall time, real-time factor (simulated time / wall
time) and ``complete``. :func:`formation_error` is the same error over the recorded rows,
for the figures.
"""

from __future__ import annotations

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


def summarize(record: FlightRecord, *, metrics: dict[str, Any], settle_time: float,
              channel: dict[str, Any] | None, wall_time: float, complete: bool,
              error: str | None = None, scenario: str = "", stop_time: float | None = None,
              steps: int | None = None) -> dict[str, Any]:
    """Build the summary of a run (JSON-ready).

    Parameters
    ----------
    record : FlightRecord
        The recorded signals (possibly up to a failure): the rows counted.
    metrics : dict
        The flight metrics of every step flown
        (:meth:`~cosim_formation.metrics.FlightMetrics.result`).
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
    reached = metrics.get("time_reached")
    if reached is None and len(record):
        reached = _round(float(record.time[-1]))
    simulated = reached - float(record.time[0]) if reached is not None and len(record) \
        else 0.0
    return {
        "scenario": scenario,
        "complete": bool(complete),
        "error": error,
        "stop_time": stop_time,
        "time_reached": reached,
        "steps": max(len(record) - 1, 0) if steps is None else int(steps),
        "recorded_rows": len(record),
        "wall_time": _round(wall_time),
        "real_time_factor": _round(simulated / wall_time) if wall_time > 0 else None,
        "settle_time": settle_time,
        "followers": metrics["followers"],
        "min_distance": metrics["min_distance"],
        "relay_takeover": metrics["relay"],
        "links": channel,
    }


def missing_metrics(summary: dict[str, Any]) -> list[str]:
    """The follower metrics of ``summary`` that are None (not finite), as ``follower.key``."""
    missing = []
    for follower, metrics in summary["followers"].items():
        missing += [f"{follower}.{key}" for key in ("rms_after_settle", "max_after_settle",
                                                    "final_error_norm") if metrics[key] is None]
        missing += [f"{follower}.final_error[{i}]"
                    for i, v in enumerate(metrics["final_error"]) if v is None]
    return missing
