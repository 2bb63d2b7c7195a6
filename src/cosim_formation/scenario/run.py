"""Fly a loaded scenario and write its results.

:func:`fly` builds the diagram, runs the master (stopping on a non-finite signal) and
returns the record; a run that fails part way returns what was recorded up to the
failure, marked incomplete. :func:`run_scenario` also writes, into the output folder,

- ``timeseries.csv``: ``time`` then ``vehicle.signal`` columns (17 significant digits;
  other precisions, or ``timeseries.npz``, by option: :mod:`cosim_formation.results`);
- ``summary.json``: see :mod:`cosim_formation.report.summary`;
- the figures of :mod:`cosim_formation.report.figures`;
- on request, ``animation.gif`` (and ``.mp4``) of :mod:`cosim_formation.report.animation`;
- ``report.html``: the page of :mod:`cosim_formation.report.html` (the scenario, the
  summary, the figures and the animation, in one self-contained file).

The output folder is written whole (:func:`cosim_formation.atomic.staged_folder`): a
reader sees the previous run's folder or this one, never a mix, and a crash while writing
leaves the previous folder as it was.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.atomic import staged_folder
from cosim_formation.errors import SimulationError
from cosim_formation.master import Master, Recorder, Result
from cosim_formation.master.observers import Observer, ProgressBar, WallTimeBudget
from cosim_formation.report.events import Event, flight_events
from cosim_formation.report.html import write_run_page
from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import missing_metrics, summarize
from cosim_formation.scenario import kinds
from cosim_formation.scenario.builder import Flight, build
from cosim_formation.scenario.envelope import FlightEnvelope
from cosim_formation.scenario.loader import LoadedScenario

TIMESERIES = "timeseries.csv"
SUMMARY = "summary.json"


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
    animation_seconds : float or None
        Seconds the animation took to write (None: none written).

    """

    record: FlightRecord
    summary: dict[str, Any]
    complete: bool
    error: str | None
    files: list[Path]
    animation_seconds: float | None = None


def signal_names(loaded: LoadedScenario) -> list[str]:
    """The ``vehicle.signal`` columns of timeseries.csv, in order."""
    sc = loaded.scenario
    if sc.simulation.record is not None:
        return list(dict.fromkeys(sc.simulation.record))
    names = []
    for v in sc.vehicles:
        names += [f"{v.name}.{s}" for s in kinds.signal_names(
            v.role, predicted=v.role == "follower" and sc.compensation(v.name) != "none")]
    return names


def _record(result: Result, flight: Flight, roles: dict[str, str]) -> FlightRecord:
    signals = {}
    for name, (port, index) in flight.signals.items():
        values = result[port]
        signals[name] = np.ascontiguousarray(values if index is None else values[:, index])
    return FlightRecord(time=result.time, roles=roles, signals=signals)


@dataclass(frozen=True)
class Flown:
    """One flight of a scenario (see :func:`fly_run`).

    Attributes
    ----------
    record : FlightRecord
        The recorded signals (up to the failure for an incomplete run).
    flight : Flight
        The built diagram (its channel holds the link counters).
    wall_time : float
        Seconds the stepping took.
    error : str or None
        None for a complete run, else why it stopped.
    steps : int
        Steps flown (the step of the failure for an incomplete run).

    """

    record: FlightRecord
    flight: Flight
    wall_time: float
    error: str | None
    steps: int


def observers_for(loaded: LoadedScenario, flight: Flight) -> list[Observer]:
    """The flight envelope, and the wall-time budget when ``[simulation] wall_time`` is set."""
    sim = loaded.scenario.simulation
    observers: list[Observer] = [FlightEnvelope(
        sim.envelope, flight.signals, [v.name for v in loaded.scenario.vehicles])]
    if sim.wall_time is not None:
        observers.append(WallTimeBudget(sim.wall_time))
    return observers


def fly_run(loaded: LoadedScenario, *, progress: bool = False) -> Flown:
    """Build and run a scenario inside its flight envelope.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    progress : bool
        Show a progress bar (tqdm, on stderr).

    Returns
    -------
    Flown

    """
    sc = loaded.scenario
    flight = build(loaded)
    h, stop = sc.simulation.step, sc.simulation.stop_time
    observers = observers_for(loaded, flight)
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sc.steps, unit="step", desc=loaded.path.stem, leave=False)
        observers.append(ProgressBar(bar, period=max(1, sc.steps // 200)))
    recorder = Recorder(flight.recorded_ports, every=sc.simulation.record_every)
    master = Master(flight.diagram, step=h, recorder=recorder, observers=observers,
                    algorithm=sc.simulation.algorithm)
    error = None
    steps = sc.steps
    start = time.perf_counter()
    try:
        result = master.run(stop)
        flight.ended = result.ended
        if result.end_time is not None:
            steps = round((result.end_time - 0.0) / h)
    except SimulationError as exc:
        result = getattr(exc, "result", None) or master.recorder.result(complete=False)
        error = str(exc)
        steps = int(getattr(exc, "step", 0))
    finally:
        wall = time.perf_counter() - start
    roles: dict[str, str] = {v.name: v.role for v in sc.vehicles}
    return Flown(record=_record(result, flight, roles), flight=flight, wall_time=wall,
                 error=error, steps=steps)


def fly(loaded: LoadedScenario, *, progress: bool = False) -> tuple[FlightRecord, Flight,
                                                                     float, str | None]:
    """:func:`fly_run` as a tuple ``(record, flight, wall_time, error)``."""
    flown = fly_run(loaded, progress=progress)
    return flown.record, flown.flight, flown.wall_time, flown.error


def summary_of(loaded: LoadedScenario, flown: Flown) -> dict[str, Any]:
    """The summary of a flight; a run with a metric that is not finite is not complete."""
    sc = loaded.scenario
    flight = flown.flight
    settle = sc.settle_time
    if flight.ended is not None and len(flown.record):  # ended early by a block: complete
        settle = min(settle, float(flown.record.time[-1]))
    summary = summarize(
        flown.record, settle_time=settle,
        channel=None if flight.channel is None else flight.channel.statistics(),
        wall_time=flown.wall_time, complete=flown.error is None, error=flown.error,
        scenario=str(loaded.path), stop_time=sc.simulation.stop_time, steps=flown.steps)
    for f, metrics in summary["followers"].items():
        metrics["compensation"] = sc.compensation(f)
    if flight.ended is not None:  # complete, but ended early by a block (an FMU's request)
        summary["ended_early"] = flight.ended
    missing = missing_metrics(summary) if summary["complete"] else []
    if missing:
        summary.update(complete=False, error=f"metrics that are not finite: {missing}")
    return summary


def master_description(loaded: LoadedScenario, flight: Flight) -> dict[str, Any]:
    """The algorithm of the run and, for Gauss-Seidel, the order the blocks were stepped in."""
    algorithm = loaded.scenario.simulation.algorithm
    described: dict[str, Any] = {"algorithm": algorithm, "step": loaded.scenario.simulation.step}
    if algorithm == "gauss-seidel":
        described["order"] = list(flight.diagram.blocks)
    return described


def write_timeseries(record: FlightRecord, names: list[str], path: Path, *,
                     format: str = "csv", digits: int = 17) -> Path:
    """Write ``time`` and the named signals (whole or not at all).

    ``format`` and ``digits``: see :mod:`cosim_formation.results` (the default, a CSV at 17
    significant digits, round-trips float64).
    """
    values = np.column_stack([record.signals[n] for n in names]) if len(record) and names \
        else np.empty((len(record), len(names)))
    from cosim_formation.results import write_table  # 17 digits: formatted in C if it can

    return write_table(path, time=record.time, columns=names, values=values, format=format,
                       digits=digits)


def run_scenario(loaded: LoadedScenario, *, out_dir: str | os.PathLike[str],
                 progress: bool = False, figures: bool = True, animate: bool = False,
                 results: str = "csv", digits: int = 17, estimate_error: bool = False
                 ) -> Outcome:
    """Fly a scenario and write timeseries.csv, summary.json and the figures.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    out_dir : path-like
        Output folder (created when missing; replaced whole).
    progress : bool
        Show a progress bar.
    figures : bool
        Also draw the figures.
    animate : bool
        Also write the animation (see :mod:`cosim_formation.report.animation`).
    results : {"csv", "npz"}
        Format of the time series: ``timeseries.csv`` or ``timeseries.npz``
        (:mod:`cosim_formation.results`).
    digits : int
        Significant digits of the CSV (17, the default, round-trips float64).
    estimate_error : bool
        Also fly the scenario at h/2 and put the estimated position error of every
        vehicle in summary.json (``error_estimate``, see
        :mod:`cosim_formation.scenario.estimate`; None for an incomplete run).

    Returns
    -------
    Outcome
        ``complete`` False when the run stopped part way; its results up to the failure
        are written all the same.

    """
    flown = fly_run(loaded, progress=progress)
    record = flown.record
    summary = summary_of(loaded, flown)
    error = summary["error"] if not summary["complete"] else None
    summary["master"] = master_description(loaded, flown.flight)
    if estimate_error:
        from cosim_formation.scenario.estimate import estimate_error as estimate

        summary["error_estimate"] = estimate(loaded, record) if error is None else None
    note = "" if error is None else f"incomplete: stopped at t = {summary['time_reached']} s"
    sc = loaded.scenario
    extra = _Extras(note=note if figures else None, events=flight_events(sc, record),
                    animate=animate, loaded=loaded)
    files = _write_all(Path(out_dir), record, signal_names(loaded), summary, extra,
                       results=results, digits=digits)
    return Outcome(record=record, summary=summary, complete=error is None, error=error,
                   files=files, animation_seconds=extra.animation_seconds)


@dataclass
class _Extras:
    """What is drawn beside the data: figures (note None: none), the animation."""

    note: str | None
    events: list[Event]
    animate: bool
    loaded: LoadedScenario
    animation_seconds: float | None = None

    def page(self, folder: Path, summary: dict[str, Any], staged: list[Path]) -> Path:
        """Write report.html from the staged figures and animation."""
        sc, path = self.loaded.scenario, self.loaded.path
        text = path.read_text(encoding="utf-8") if path.is_file() else ""
        return write_run_page(
            folder, summary, scenario_text=text, title=sc.title or path.stem,
            description=sc.description, figures=[p for p in staged if p.suffix == ".png"],
            animation=next((p for p in staged if p.suffix == ".gif"), None),
            note=self.note or "")


def _write_all(out: Path, record: FlightRecord, names: list[str], summary: dict[str, Any],
               extra: _Extras, *, results: str = "csv", digits: int = 17) -> list[Path]:
    """Stage every file, then exchange the staging folder with ``out``."""
    series = TIMESERIES if results == "csv" else f"timeseries.{results}"
    with staged_folder(out) as stage:
        staged = [write_timeseries(record, names, stage / series, format=results,
                                   digits=digits)]
        if extra.note is not None:
            from cosim_formation.report.figures import write_figures  # matplotlib: to draw

            staged += write_figures(record, stage, note=extra.note, events=extra.events)
        if extra.animate:
            from cosim_formation.report.animation import animate, schedules

            written = animate(record, schedules(extra.loaded.scenario), stage)
            staged += written.files
            extra.animation_seconds = written.seconds
        staged.append(extra.page(stage, summary, staged))
        summary_path = stage / SUMMARY
        summary_path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        staged.append(summary_path)
    out = Path(os.path.abspath(out))
    return [out / path.name for path in staged]
