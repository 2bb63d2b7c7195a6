"""One run of a campaign, as it runs on a worker: validate, fly, summarise, never raise.

:func:`execute_run` returns a JSON-ready record whatever happens. Its ``status`` is

- ``"ok"``: the co-simulation ran to the stop time;
- ``"failed"``: it stopped part way (a diverging plant, a failing FMU call) or its diagram
  could not be built; the metrics describe the run up to the failure;
- ``"invalid"``: the scenario refused the run's values (e.g. a negative mass);
- ``"error"``: anything else went wrong (the message says what).

The metrics come from the run's summary (see :mod:`cosim_formation.report.summary`):
``max_error``, ``rms_error``, ``final_error`` (the largest over the followers of their
``max_after_settle``, ``rms_after_settle``, ``final_error_norm``, m), ``min_distance`` (m),
``lost_fraction`` (samples lost / samples sent while their link was up), ``time_reached`` (s),
``wall_time`` (s of the master's run), and per follower ``<name>.max_after_settle``,
``<name>.rms_after_settle``, ``<name>.final_error_norm``, ``<name>.age_states_max``,
``<name>.age_outputs_max``.
"""

from __future__ import annotations

import multiprocessing
import time
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.fmu import reuse
from cosim_formation.scenario.flying import fly_run
from cosim_formation.scenario.loader import scenario_from_data
from cosim_formation.scenario.run import summary_of
from cosim_formation.sweep.sampling import RunSpec
from cosim_formation.sweep.schema import FOLLOWER_METRICS


def _largest(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return max(known) if known else None


def metrics(summary: dict[str, Any]) -> dict[str, Any]:
    """The flat metrics of a run from its summary (see the module docstring)."""
    followers = summary.get("followers", {})
    out: dict[str, Any] = {
        "max_error": _largest([f["max_after_settle"] for f in followers.values()]),
        "rms_error": _largest([f["rms_after_settle"] for f in followers.values()]),
        "final_error": _largest([f["final_error_norm"] for f in followers.values()]),
        "min_distance": (summary.get("min_distance") or {}).get("distance"),
        "lost_fraction": _lost_fraction(summary.get("links")),
        "time_reached": summary.get("time_reached"),
        "wall_time": summary.get("wall_time"),
    }
    for name, f in followers.items():
        out.update({f"{name}.{k}": f[k] for k in FOLLOWER_METRICS[:3]})
        out.update({f"{name}.{k}_max": f[k]["max"] for k in ("age_states", "age_outputs")})
    return out


def _lost_fraction(channel: dict[str, Any] | None) -> float | None:
    if not channel or not channel.get("links"):
        return None
    up = lost = 0
    for link in channel["links"].values():
        for kind in link.values():
            up += kind.get("sent", 0) - kind.get("down", 0)
            lost += kind.get("lost", 0)
    return lost / up if up else None


def execute_run(run: RunSpec, *, base: Path, fmu_dirs: list[Path] | None = None
                ) -> dict[str, Any]:
    """Fly one run and describe it; never raises for a problem of the run.

    Parameters
    ----------
    run : RunSpec
        The run.
    base : Path
        The base scenario file (plant FMUs are looked up beside it first).
    fmu_dirs : list of Path, optional
        Further folders for plant FMUs (the scenario loader's defaults when None).

    Returns
    -------
    dict
        ``run``, ``status``, ``error`` (None or the message), ``scenario_seed``,
        ``parameters`` (column -> value) and ``metrics`` (see :data:`METRICS`).

    """
    record: dict[str, Any] = {"run": run.index, "status": "ok", "error": None,
                              "scenario_seed": run.scenario_seed,
                              "parameters": dict(run.values), "metrics": {}}
    start = time.perf_counter()
    try:
        loaded = scenario_from_data(run.scenario, path=base, source=f"run {run.index}",
                                    fmu_dirs=fmu_dirs)
        flown = fly_run(loaded)
        with np.errstate(over="ignore", invalid="ignore"):  # a diverged run overflows
            summary = summary_of(loaded, flown)
        summary["scenario"] = str(base)
        record["metrics"] = metrics(summary)
        if not summary["complete"]:
            record.update(status="failed", error=summary["error"])
    except ScenarioError as exc:
        record.update(status="invalid", error=str(exc))
    except CosimError as exc:
        record.update(status="failed", error=str(exc))
    except Exception as exc:  # a run must never stop the campaign: record why it failed
        record.update(status="error", error=f"{type(exc).__name__}: {exc}")
    if record["metrics"].get("wall_time") is None:
        record["metrics"]["wall_time"] = round(time.perf_counter() - start, 6)
    return record


def execute_run_on_worker(run: RunSpec, *, base: Path, fmu_dirs: list[Path] | None = None
                          ) -> dict[str, Any]:
    """:func:`execute_run` on a campaign's worker: a worker process keeps its FMU instances.

    In a worker process of its own (a child process, as a Dask nanny starts), the FMU
    instances are reset and reused by its next runs
    (:func:`cosim_formation.fmu.reuse.keep_for_process`) and freed when it exits; a worker
    thread inside another program's process leaves that process's instances alone.
    """
    if multiprocessing.parent_process() is not None:
        reuse.keep_for_process()
    return execute_run(run, base=base, fmu_dirs=fmu_dirs)
