"""Fly a loaded scenario and write its results.

:func:`fly` builds the diagram, runs the master (stopping on a non-finite signal) and
returns the record; a run that fails part way returns what was recorded up to the
failure, marked incomplete. :func:`run_scenario` also writes, into the output folder,

- ``timeseries.csv``: ``time`` then ``vehicle.signal`` columns (17 significant digits;
  other precisions, or ``timeseries.npz``, by option: :mod:`cosim_formation.results`);
- ``summary.json``: see :mod:`cosim_formation.report.summary`;
- the figures of :mod:`cosim_formation.report.figures`.

All files are first written into a staging folder beside the output folder and then
moved into it, ``summary.json`` last: a crash while writing leaves the output folder as
it was, and a present ``summary.json`` describes the files beside it.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.errors import SimulationError
from cosim_formation.master import Block, Master, Recorder, Result
from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import summarize
from cosim_formation.scenario import schema
from cosim_formation.scenario.builder import Flight, build
from cosim_formation.scenario.loader import LoadedScenario

TIMESERIES = "timeseries.csv"
SUMMARY = "summary.json"


class ProgressBlock(Block):
    """An observer with no ports: moves a progress bar every ``period`` steps."""

    def __init__(self, name: str, *, bar: Any, step: float, period: int) -> None:
        super().__init__(name, period=period)
        self.bar = bar
        self.h = step
        self.done = 0

    def initialize(self, t0: float) -> None:
        """Start at zero."""
        self.done = 0

    def output(self, t: float) -> None:
        """Move the bar to the current step."""
        k = round((t - self.t0) / self.h)
        self.bar.update(k - self.done)
        self.done = k


@dataclass(frozen=True)
class Outcome:
    """What a run gave.

    Attributes
    ----------
    record : FlightRecord
        The recorded signals (up to the failure for an incomplete run).
    summary : dict
        The content of summary.json.
    complete : bool
        False when the run stopped part way.
    error : str or None
        Why it stopped.
    files : list of Path
        The files written (empty when nothing was written).

    """

    record: FlightRecord
    summary: dict[str, Any]
    complete: bool
    error: str | None
    files: list[Path]


def signal_names(loaded: LoadedScenario) -> list[str]:
    """The ``vehicle.signal`` columns of timeseries.csv, in order."""
    sc = loaded.scenario
    if sc.simulation.record is not None:
        return list(dict.fromkeys(sc.simulation.record))
    names = []
    for v in sc.vehicles:
        signals = schema.LEADER_SIGNALS if v.role == "leader" else schema.FOLLOWER_SIGNALS
        names += [f"{v.name}.{s}" for s in signals]
    return names


def _record(result: Result, flight: Flight, roles: dict[str, str]) -> FlightRecord:
    signals = {}
    for name, (port, index) in flight.signals.items():
        values = result[port]
        signals[name] = np.ascontiguousarray(values if index is None else values[:, index])
    return FlightRecord(time=result.time, roles=roles, signals=signals)


def fly(loaded: LoadedScenario, *, progress: bool = False) -> tuple[FlightRecord, Flight,
                                                                     float, str | None]:
    """Build and run a scenario.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    progress : bool
        Show a progress bar (tqdm, on stderr).

    Returns
    -------
    record : FlightRecord
    flight : Flight
        The built diagram (its channel holds the link counters).
    wall_time : float
        Seconds the run took.
    error : str or None
        None for a complete run, else why it stopped.

    """
    sc = loaded.scenario
    flight = build(loaded)
    h, stop = sc.simulation.step, sc.simulation.stop_time
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sc.steps, unit="step", desc=loaded.path.stem, leave=False)
        period = max(1, sc.steps // 200)
        flight.diagram.add(ProgressBlock("progress", bar=bar, step=h, period=period))
    recorder = Recorder(flight.recorded_ports, every=sc.simulation.record_every)
    master = Master(flight.diagram, step=h, recorder=recorder, check_finite=True)
    error = None
    start = time.perf_counter()
    try:
        result = master.run(stop)
    except SimulationError as exc:
        result = getattr(exc, "result", None) or master.recorder.result(complete=False)
        error = str(exc)
    finally:
        wall = time.perf_counter() - start
        if bar is not None:
            bar.close()
    roles = {v.name: v.role for v in sc.vehicles}
    return _record(result, flight, roles), flight, wall, error


def write_timeseries(record: FlightRecord, names: list[str], path: Path, *,
                     format: str = "csv", digits: int = 17) -> Path:
    """Write ``time`` and the named signals (whole or not at all).

    ``format`` and ``digits``: see :mod:`cosim_formation.results` (the default, a CSV at 17
    significant digits, round-trips float64).
    """
    values = np.column_stack([record.signals[n] for n in names]) if len(record) else \
        np.empty((0, len(names)))
    if format == "csv" and digits == 17:
        table = Result(time=record.time, columns=tuple(names), values=values, ports={})
        return table.write_csv(path)
    from cosim_formation.results import write_table

    return write_table(path, time=record.time, columns=names, values=values, format=format,
                       digits=digits)


def run_scenario(loaded: LoadedScenario, *, out_dir: str | os.PathLike[str],
                 progress: bool = False, figures: bool = True, results: str = "csv",
                 digits: int = 17) -> Outcome:
    """Fly a scenario and write timeseries.csv, summary.json and the figures.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    out_dir : path-like
        Output folder (created when missing; files of the same names are replaced).
    progress : bool
        Show a progress bar.
    figures : bool
        Also draw the figures.
    results : {"csv", "npz"}
        Format of the time series: ``timeseries.csv`` or ``timeseries.npz``
        (:mod:`cosim_formation.results`).
    digits : int
        Significant digits of the CSV (17, the default, round-trips float64).

    Returns
    -------
    Outcome
        ``complete`` False when the run stopped part way; its results up to the failure
        are written all the same.

    """
    record, flight, wall, error = fly(loaded, progress=progress)
    sc = loaded.scenario
    summary = summarize(
        record, settle_time=sc.report.settle_time,
        channel=None if flight.channel is None else flight.channel.statistics(),
        wall_time=wall, complete=error is None, error=error, scenario=str(loaded.path),
        stop_time=sc.simulation.stop_time)
    note = "" if error is None else f"incomplete: stopped at t = {summary['time_reached']} s"
    files = _write_all(Path(out_dir), record, signal_names(loaded), summary,
                       note if figures else None, results=results, digits=digits)
    return Outcome(record=record, summary=summary, complete=error is None, error=error,
                   files=files)


def _write_all(out: Path, record: FlightRecord, names: list[str], summary: dict[str, Any],
               note: str | None, *, results: str = "csv", digits: int = 17) -> list[Path]:
    """Stage every file, then move them into ``out``; no figures when ``note`` is None."""
    series = TIMESERIES if results == "csv" else f"timeseries.{results}"
    out = out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        staged = [write_timeseries(record, names, stage / series, format=results,
                                   digits=digits)]
        if note is not None:
            from cosim_formation.report.figures import write_figures  # matplotlib: to draw

            staged += write_figures(record, stage, note=note)
        summary_path = stage / SUMMARY
        summary_path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        staged.append(summary_path)
        out.mkdir(exist_ok=True)
        files = []
        for path in staged:
            os.replace(path, out / path.name)
            files.append(out / path.name)
        return files
    finally:
        shutil.rmtree(stage, ignore_errors=True)
