"""``cosim-formation report RESULTS``: redraw the figures and report.html of a results folder.

A results folder of ``run`` holds its time series (``timeseries.csv``, ``.npz`` or
``.mat``), ``summary.json`` and ``scenario.toml`` (the scenario as flown):
:func:`redraw` reads them back, draws the figures (and, on request, the animation) again
and writes the page, without flying anything. The numbers are the summary's, computed
from every step when the run flew; they are not computed again from the time series,
which may hold only some steps (``record_every``, ``record``). The folder is replaced
whole, as ``run`` replaces it (:func:`cosim_formation.atomic.staged_folder`): its other
files are kept, its marker says the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.atomic import MARKER, output_lock, read_identity, staged_folder
from cosim_formation.errors import ResultFileError
from cosim_formation.report.events import flight_events
from cosim_formation.report.figures import FIGURES
from cosim_formation.report.html import REPORT
from cosim_formation.report.record import FlightRecord
from cosim_formation.results import FORMATS, read_table
from cosim_formation.scenario.loader import LoadedScenario, read_toml, validate
from cosim_formation.scenario.provenance import FLOWN

#: the animation's files, drawn again only on request (else kept as they are)
ANIMATION = ("animation.gif", "animation.mp4")


def series_file(folder: Path) -> Path:
    """The time series of a results folder (``timeseries.csv``, ``.npz`` or ``.mat``).

    Raises
    ------
    ResultFileError
        None there (naming the folder and the names looked for).

    """
    names = [f"timeseries{suffix}" for suffix in FORMATS.values()]
    found = [folder / n for n in names if (folder / n).is_file()]
    if not found:
        raise ResultFileError(f"{folder}: no time series ({', '.join(names)}); is it the "
                              "results folder of 'cosim-formation run'?")
    return found[0]


def read_results(folder: str | os.PathLike[str]
                 ) -> tuple[LoadedScenario, FlightRecord, dict[str, Any]]:
    """The scenario as flown, the record and the summary of a results folder.

    Raises
    ------
    ResultFileError
        A file is missing (``scenario.toml`` is written since this version: an older
        folder is flown again) or does not hold what ``run`` writes.

    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ResultFileError(f"{folder}: no such results folder")
    flown = folder / FLOWN
    summary_path = folder / "summary.json"
    for path, why in ((summary_path, "the run's summary"),
                      (flown, "the scenario as flown; results of an earlier version lack it: "
                              "fly the scenario again")):
        if not path.is_file():
            raise ResultFileError(f"{folder}: no {path.name} ({why})")
    scenario = validate(read_toml(flown), source=str(flown))
    loaded = LoadedScenario(path=flown, scenario=scenario)
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise ResultFileError(f"{summary_path}: not JSON: {exc}") from exc
    time, columns, values = read_table(series_file(folder))
    signals = {name: np.ascontiguousarray(values[:, j]) for j, name in enumerate(columns)}
    record = FlightRecord(time=time, roles={v.name: v.role for v in scenario.vehicles},
                          signals=signals)
    return loaded, record, summary


def redraw(folder: str | os.PathLike[str], *, animate: bool = False) -> list[Path]:
    """Draw the figures (and the animation) and write report.html again; the paths written.

    Without ``animate`` an animation the folder holds is kept, and shown on the page.

    Raises
    ------
    ResultFileError
        See :func:`read_results`; or the time series lacks a signal the figures draw (a
        run with a ``record`` list), named.

    """
    from cosim_formation.scenario.run import Drawing, draw_run, incomplete_note

    out = Path(folder)
    loaded, record, summary = read_results(out)
    sc = loaded.scenario
    title = sc.title or Path(str(summary.get("scenario", out.name))).stem
    # the relay's instants are the run's, from every step: the record may hold only some
    # of them (record_every), so they are read from the summary
    drawing = Drawing(note=incomplete_note(summary), animate=animate, title=title,
                      events=flight_events(sc, record, summary.get("relay_takeover") or []))
    drawn = (*FIGURES, REPORT, *(ANIMATION if animate else ()))
    with staged_folder(out, identity=read_identity(out)) as stage:
        for path in out.iterdir():  # what is not drawn is kept as it is
            if path.name in drawn or path.name == MARKER or not path.is_file():
                continue
            try:
                os.link(path, stage / path.name)
            except OSError:
                shutil.copy2(path, stage / path.name)
        try:
            staged, _ = draw_run(stage, record, loaded, summary, drawing,
                                 text=(out / FLOWN).read_text(encoding="utf-8"))
        except KeyError as exc:
            raise ResultFileError(f"{out}: the time series lacks {exc}, which the figures "
                                  "draw (the run recorded a [simulation] record list): "
                                  "fly it again without one") from None
    return [out / p.name for p in staged]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``report``."""
    parser.add_argument("results", type=Path,
                        help="a results folder of 'cosim-formation run' (its time series, "
                             "summary.json and scenario.toml)")
    parser.add_argument("--animate", action="store_true",
                        help="also write the animation again (animation.gif, and .mp4 with "
                             "ffmpeg)")


def run(args: argparse.Namespace) -> int:
    """Redraw, and say what was written."""
    with output_lock(args.results):
        written = redraw(args.results, animate=args.animate)
    sys.stdout.write(f"{args.results}: {len(written)} files drawn again; report: "
                     f"{args.results / 'report.html'}\n")
    return 0
