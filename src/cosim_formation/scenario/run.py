"""Fly a loaded scenario and write its results.

:func:`~cosim_formation.scenario.flying.fly` builds the diagram, runs the master (stopping
on a non-finite signal) and returns the record; a run that fails part way returns what was
recorded up to the failure, marked incomplete. :func:`fly` here is the Python API's: a
scenario, a file or a shipped name in, its record and summary out.
:func:`run_scenario` flies it and writes, into the output folder,

- ``timeseries.csv``: ``time`` then ``vehicle.signal`` columns (17 significant digits;
  other precisions, or ``timeseries.npz``, by option: :mod:`cosim_formation.results`);
- ``summary.json``: see :mod:`cosim_formation.report.summary`; its ``provenance`` says
  what the run was (:mod:`cosim_formation.scenario.provenance`);
- ``scenario.toml``: the scenario as flown, every option applied, which ``run`` flies
  again to the same time series;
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
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.atomic import staged_folder, write_text_atomically
from cosim_formation.policy import ExecutionPolicy
from cosim_formation.report.events import Event, flight_events
from cosim_formation.report.html import write_run_page
from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import missing_metrics, summarize
from cosim_formation.scenario import kinds
from cosim_formation.scenario.flying import Flown, fly_run
from cosim_formation.scenario.loader import LoadedScenario, load_scenario
from cosim_formation.scenario.provenance import FLOWN, flown_text, run_provenance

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
    return [f"{v.name}.{s}" for v in sc.vehicles for s in kinds.signal_names(sc, v)]


def summary_of(loaded: LoadedScenario, flown: Flown) -> dict[str, Any]:
    """The summary of a flight; a run with a metric that is not finite is not complete."""
    sc = loaded.scenario
    flight = flown.flight
    settle = sc.settle_time
    reached = flown.metrics["time_reached"]
    if flight.ended is not None and reached is not None:  # ended early by a block: complete
        settle = min(settle, reached)
    summary = summarize(
        flown.record, metrics=flown.metrics, settle_time=settle,
        channel=None if flight.channel is None else flight.channel.statistics(),
        wall_time=flown.wall_time, complete=flown.error is None, error=flown.error,
        scenario=str(loaded.path), stop_time=sc.simulation.stop_time, steps=flown.steps)
    for f, metrics in summary["followers"].items():
        metrics["compensation"] = sc.compensation(f)
    if flight.ended is not None:  # complete, but ended early by a block (an FMU's request)
        summary["ended_early"] = flight.ended
    summary["provenance"] = flown.provenance
    summary["settle_note"] = settle_note(flown.metrics, settle)
    missing = missing_metrics(summary) if summary["complete"] else []
    if missing:
        summary.update(complete=False, error=f"metrics that are not finite: {missing}")
    return summary


#: fewer steps than this after the settle time: the summary says so
MIN_SETTLE_STEPS = 50


def settle_note(metrics: dict[str, Any], settle_time: float) -> str | None:
    """Why the statistics after the settle time mean little (None: they are fine).

    Parameters
    ----------
    metrics : dict
        The flight's metrics (:meth:`FlightMetrics.result`): ``settled_samples``, the steps
        flown from the settle time on (every step, whatever was recorded), and
        ``time_reached``, the last step flown, s.
    settle_time : float
        Where the statistics start, s.

    Returns
    -------
    str or None
        The note when the window holds fewer than :data:`MIN_SETTLE_STEPS` steps (a flight
        that ends at or just after its settle time): how many, and how to get more.

    """
    end = metrics.get("time_reached")
    steps = int(metrics.get("settled_samples", 0))
    if end is None or steps >= MIN_SETTLE_STEPS:
        return None
    return (f"the statistics after the settle time (t = {settle_time:g} to {end:g} s) rest "
            f"on {steps} step{'s' if steps != 1 else ''}, too few to mean much "
            f"(fewer than {MIN_SETTLE_STEPS}): start them earlier (--settle-time, "
            "[report] settle_time) or fly longer")


def csv_provenance(digits: int, execution: ExecutionPolicy | None) -> dict[str, Any]:
    """How timeseries.csv is formatted: ``asked``, ``ran`` (``c`` or ``numpy``), ``reason``."""
    from cosim_formation.results.csv17 import formatter

    described: dict[str, Any] = dict(formatter(execution))
    if digits != 17 and described["ran"] == "c":
        described.update(ran="numpy", reason=f"{digits} digits: numpy.savetxt writes fewer "
                         "than 17 digits")
    return described


def write_timeseries(record: FlightRecord, names: list[str], path: Path, *,
                     format: str = "csv", digits: int = 17,
                     execution: ExecutionPolicy | None = None) -> Path:
    """Write ``time`` and the named signals (whole or not at all).

    ``format`` and ``digits``: see :mod:`cosim_formation.results` (the default, a CSV at 17
    significant digits, round-trips float64); ``execution``: the policy whose ``csv``
    chooses the 17-digit formatter (default: the environment's).
    """
    values = np.column_stack([record.signals[n] for n in names]) if len(record) and names \
        else np.empty((len(record), len(names)))
    from cosim_formation.results import write_table  # 17 digits: formatted in C if it can

    return write_table(path, time=record.time, columns=names, values=values, format=format,
                       digits=digits, execution=execution)


def run_scenario(loaded: LoadedScenario, *, out_dir: str | os.PathLike[str],
                 progress: bool = False, figures: bool = True, animate: bool = False,
                 results: str = "csv", digits: int = 17, estimate_error: bool = False,
                 policy: ExecutionPolicy | None = None, command: str | None = None,
                 overrides: Mapping[str, Any] | None = None,
                 identity: Mapping[str, Any] | None = None) -> Outcome:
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
    results : {"csv", "npz", "mat"}
        Format of the time series: ``timeseries.csv``, ``timeseries.npz`` or
        ``timeseries.mat`` (:mod:`cosim_formation.results`).
    digits : int
        Significant digits of the CSV (17, the default, round-trips float64).
    estimate_error : bool
        Also fly the scenario at h/2 and put the estimated position error of every
        vehicle in summary.json (``error_estimate``, see
        :mod:`cosim_formation.scenario.estimate`; None for an incomplete run).
    policy : ExecutionPolicy, optional
        Which loop steps the run (default: the environment's); summary.json's
        ``provenance`` says what ran.
    command : str, optional
        The command line, for the provenance (None: flown from Python).
    overrides : mapping, optional
        Option -> value of each option that changed the scenario, for the provenance.
    identity : mapping, optional
        What the folder holds, for its marker (:func:`cosim_formation.atomic.check_output`
        refuses to replace another command's results).

    Returns
    -------
    Outcome
        ``complete`` False when the run stopped part way; its results up to the failure
        are written all the same.

    """
    flown = fly_run(loaded, progress=progress, policy=policy)
    record = flown.record
    summary = flight_summary(loaded, flown, command=command, overrides=overrides)
    if results == "csv":
        summary["provenance"]["csv"] = csv_provenance(digits, policy)
    error = summary["error"] if not summary["complete"] else None
    if estimate_error:
        from cosim_formation.scenario.estimate import estimate_error as estimate

        summary["error_estimate"] = estimate(loaded, record) if error is None else None
    drawing = Drawing(note=incomplete_note(summary) if figures else None,
                      events=flight_events(loaded.scenario, record, flown.metrics["relay"]),
                      animate=animate, title=loaded.scenario.title or loaded.path.stem)
    files, seconds = _write_all(Path(out_dir), record, loaded, summary, drawing,
                                results=results, digits=digits, identity=identity,
                                execution=policy)
    return Outcome(record=record, summary=summary, complete=error is None, error=error,
                   files=files, animation_seconds=seconds)


def flight_summary(loaded: LoadedScenario, flown: Flown, *, command: str | None = None,
                   overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """summary.json of a flight: its numbers, its provenance and the master's algorithm."""
    summary = summary_of(loaded, flown)
    summary["provenance"] = run_provenance(loaded, summary["provenance"], command=command,
                                           overrides=overrides)
    # the algorithm of the run and, for Gauss-Seidel, the order the blocks were stepped in
    sim = loaded.scenario.simulation
    summary["master"] = {"algorithm": sim.algorithm, "step": sim.step}
    if sim.algorithm == "gauss-seidel":
        summary["master"]["order"] = list(flown.flight.diagram.blocks)
    return summary


def incomplete_note(summary: Mapping[str, Any]) -> str:
    """The figures' note of a run that stopped part way ("" for a complete one)."""
    if summary.get("complete", True):
        return ""
    return f"incomplete: stopped at t = {summary.get('time_reached')} s"


@dataclass(frozen=True)
class Drawing:
    """What is drawn beside a run's data, by :func:`draw_run`.

    Attributes
    ----------
    note : str or None
        The figures' note (:func:`incomplete_note`); None: no figures.
    events : list of Event
        The instants the figures mark.
    animate : bool
        Also write the animation.
    title : str
        The page's title.

    """

    note: str | None
    events: list[Event]
    animate: bool
    title: str


def draw_run(stage: Path, record: FlightRecord, loaded: LoadedScenario,
             summary: dict[str, Any], drawing: Drawing, *, text: str
             ) -> tuple[list[Path], float | None]:
    """Draw the figures, the animation and report.html of a run into ``stage``.

    The page shows the figures drawn and the animation drawn, else an ``animation.gif``
    already in ``stage`` (a redraw keeps the run's). ``text`` is the scenario as flown.

    Returns
    -------
    list of Path
        The files written, report.html last.
    float or None
        Seconds the animation took (None: none drawn).

    """
    staged: list[Path] = []
    if drawing.note is not None:
        from cosim_formation.report.figures import write_figures  # matplotlib: to draw

        staged += write_figures(record, stage, note=drawing.note, events=drawing.events)
    seconds = None
    if drawing.animate:
        from cosim_formation.report.animation import animate, schedules

        written = animate(record, schedules(loaded.scenario), stage)
        staged += written.files
        seconds = written.seconds
    kept = stage / "animation.gif"
    gif = next((p for p in staged if p.suffix == ".gif"), kept if kept.is_file() else None)
    sc = loaded.scenario
    staged.append(write_run_page(
        stage, summary, scenario_text=text, title=drawing.title, description=sc.description,
        figures=[p for p in staged if p.suffix == ".png"], animation=gif,
        note=drawing.note or ""))
    return staged, seconds


def _write_all(out: Path, record: FlightRecord, loaded: LoadedScenario,
               summary: dict[str, Any], drawing: Drawing, *, results: str = "csv",
               digits: int = 17, identity: Mapping[str, Any] | None = None,
               execution: ExecutionPolicy | None = None) -> tuple[list[Path], float | None]:
    """Stage every file, then exchange the staging folder with ``out``."""
    with staged_folder(out, identity=identity) as stage:
        staged = [write_timeseries(record, signal_names(loaded), stage / f"timeseries.{results}",
                                   format=results, digits=digits, execution=execution)]
        text = flown_text(loaded)
        staged.append(write_text_atomically(stage / FLOWN, text))
        drawn, seconds = draw_run(stage, record, loaded, summary, drawing, text=text)
        staged += drawn
        staged.append(write_text_atomically(stage / SUMMARY,
                                            json.dumps(summary, indent=2) + "\n"))
    out = Path(os.path.abspath(out))
    return [out / path.name for path in staged], seconds


def fly(scenario: LoadedScenario | str | os.PathLike[str], *,
        out: str | os.PathLike[str] | None = None, figures: bool = False,
        progress: bool = False, results: str = "csv",
        policy: ExecutionPolicy | None = None) -> Outcome:
    """Fly a scenario from Python: its record and summary (and its files, with ``out``).

    Parameters
    ----------
    scenario : LoadedScenario, str or path-like
        A loaded scenario (:func:`~cosim_formation.scenario.load_scenario`, changed with
        ``with_changes``), a scenario file or the name of a shipped one.
    out : path-like, optional
        Also write the results folder there, as ``run`` does (None: nothing is written).
    figures : bool
        With ``out``: also draw the figures.
    progress : bool
        Show a progress bar.
    results : {"csv", "npz", "mat"}
        With ``out``: the format of the time series.
    policy : ExecutionPolicy, optional
        Which loop steps it (default: the environment's).

    Returns
    -------
    Outcome
        ``record`` (:class:`~cosim_formation.report.record.FlightRecord`: ``time`` (n,) s,
        ``get(vehicle, signal)`` (n,)), ``summary`` (the content of summary.json),
        ``complete``, ``error`` and ``files`` (empty without ``out``).

    """
    loaded = scenario if isinstance(scenario, LoadedScenario) else load_scenario(scenario)
    if out is not None:
        return run_scenario(loaded, out_dir=out, progress=progress, figures=figures,
                            results=results, policy=policy)
    flown = fly_run(loaded, progress=progress, policy=policy)
    summary = flight_summary(loaded, flown)
    error = summary["error"] if not summary["complete"] else None
    return Outcome(record=flown.record, summary=summary, complete=error is None, error=error,
                   files=[])
