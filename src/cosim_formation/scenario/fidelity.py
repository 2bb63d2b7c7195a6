"""A fidelity study: one scenario flown on several plant models, every vehicle swapped.

``cosim-formation fidelity SCENARIO --out DIR`` flies the scenario once per plant
(by default our LinearHover, Nonlinear and HighFidelity FMUs), each vehicle on that
plant and the controllers designed as the scenario says (or ``--design``), and writes

- ``DIR/<plant>/timeseries.csv`` and ``DIR/<plant>/summary.json``: each run as
  ``cosim-formation run`` writes it (figures with ``--figures``);
- ``DIR/summary.json``: per plant and follower the formation-error metrics, and per pair
  of plants and vehicle the largest distance between the two runs' positions (m) and
  when it occurs, and per follower the largest difference of the formation errors;
- ``DIR/fidelity.png``: the formation error of each follower on each plant, and the
  position difference of each vehicle from the reference plant (Nonlinear);
- ``DIR/report.html``: the study's tables and figure, linking each run's own page.

Every plant is checked against the plant interface before the first run.
"""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.atomic import staged_folder, write_text_atomically
from cosim_formation.errors import ScenarioError
from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import formation_error
from cosim_formation.scenario.loader import LoadedScenario
from cosim_formation.scenario.run import SUMMARY, Outcome, run_scenario
from cosim_formation.scenario.swap import check_plants, with_plants

#: the plants of the study by default
PLANTS = ("LinearHover", "Nonlinear", "HighFidelity")
#: the plant the others are compared with in the figure (the first one when absent)
REFERENCE = "Nonlinear"
FIGURE = "fidelity.png"


@dataclass(frozen=True)
class Study:
    """The runs of a fidelity study and their comparison.

    Attributes
    ----------
    outcomes : dict of str to Outcome
        Plant label -> its run.
    summary : dict
        The content of ``DIR/summary.json``.
    files : list of Path
        Every file written.

    """

    outcomes: dict[str, Outcome]
    summary: dict[str, Any]
    files: list[Path]


def swapped(loaded: LoadedScenario, plants: Mapping[str, str | os.PathLike[str]], *,
            fmu_dirs: list[Path] | None = None,
            maps: Mapping[str, dict] | None = None) -> dict[str, LoadedScenario]:
    """The scenario once per plant, every vehicle on it; every plant checked first.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    plants : mapping of str to path-like
        Label -> plant FMU (a file name is also looked up in ``fmu_dirs``).
    fmu_dirs : list of Path, optional
        See :func:`~cosim_formation.scenario.swap.with_plants`.
    maps : mapping of str to dict, optional
        Label -> the plant mapping of that plant (for every vehicle flying it).

    Raises
    ------
    ScenarioError
        A plant is not found or does not offer the plant interface.

    """
    names = [v.name for v in loaded.scenario.vehicles]
    maps = dict(maps or {})
    unknown = sorted(set(maps) - set(plants))
    if unknown:
        raise ScenarioError(f"--plant-map {unknown}: no --plant with that label "
                            f"(plants: {list(plants)})")
    out = {label: with_plants(loaded, dict.fromkeys(names, path), fmu_dirs=fmu_dirs,
                              maps=dict.fromkeys(names, maps[label]) if label in maps
                              else None)
           for label, path in plants.items()}
    for case in out.values():
        check_plants(case)
    return out


def run_study(cases: Mapping[str, LoadedScenario], *, out_dir: str | os.PathLike[str],
              figures: bool = False, progress: bool = False,
              identity: Mapping[str, Any] | None = None) -> Study:
    """Fly each case into ``out_dir/<label>`` and compare them.

    Parameters
    ----------
    cases : mapping of str to LoadedScenario
        Label -> scenario (from :func:`swapped`); the figure compares each with
        :data:`REFERENCE` (or the first when it is not among them).
    out_dir : path-like
        Output folder.
    figures : bool
        Also write each run's own figures.
    progress : bool
        Show a progress bar per run.
    identity : mapping, optional
        What the folder holds, for its marker (another study is then not replaced).

    Returns
    -------
    Study
        Runs that stop part way are kept (``complete`` false in their summaries).

    """
    out = Path(os.path.abspath(out_dir))
    with staged_folder(out, identity=identity) as stage:  # exchanged whole at the end
        outcomes = {label: run_scenario(case, out_dir=stage / label, figures=figures,
                                        progress=progress)
                    for label, case in cases.items()}
        summary = compare(outcomes, cases)
        from cosim_formation.report.fidelity import fidelity_figure  # matplotlib

        staged = [f for o in outcomes.values() for f in o.files]
        staged.append(fidelity_figure({k: o.record for k, o in outcomes.items()},
                                      stage / FIGURE, reference=summary["reference"]))
        from cosim_formation.report.html import REPORT, fidelity_page

        staged.append(write_text_atomically(stage / REPORT, fidelity_page(
            summary, figure_path=staged[-1], runs=list(outcomes))))
        staged.append(write_text_atomically(stage / SUMMARY,
                                            json.dumps(summary, indent=2) + "\n"))
    files = [out / Path(f).relative_to(stage) for f in staged]
    return Study(outcomes=outcomes, summary=summary, files=files)


def compare(outcomes: Mapping[str, Outcome], cases: Mapping[str, LoadedScenario]
            ) -> dict[str, Any]:
    """The content of the study's summary.json (see the module's docstring)."""
    first = next(iter(cases.values()))
    plants = {}
    for label, outcome in outcomes.items():
        s = outcome.summary
        plants[label] = {
            "fmu": str(next(iter(cases[label].plants.values()))),
            "complete": s["complete"], "time_reached": s["time_reached"],
            "wall_time": s["wall_time"],
            "followers": {f: {k: m[k] for k in ("rms_after_settle", "max_after_settle",
                                                "final_error", "final_error_norm")}
                          for f, m in s["followers"].items()},
            "min_distance": s["min_distance"],
        }
    pairs = {f"{b} - {a}": difference(outcomes[a].record, outcomes[b].record)
             for a, b in itertools.combinations(outcomes, 2)}
    return {"scenario": str(first.path), "design": first.scenario.design.method,
            "settle_time": first.scenario.settle_time,
            "reference": REFERENCE if REFERENCE in outcomes else next(iter(outcomes)),
            "plants": plants, "differences": pairs}


def difference(a: FlightRecord, b: FlightRecord) -> dict[str, Any]:
    """How far two runs of one scenario are apart (over their common time span).

    Returns
    -------
    dict
        ``position``: vehicle -> ``{"max": m, "time": s}``, the largest ``|p_b - p_a|`` of
        the plant positions (without output disturbances); ``formation_error``:
        follower -> ``{"max": m, "time": s}``, the largest ``|e_b - e_a|``.

    """
    n = min(len(a), len(b))
    t = a.time[:n]

    def peak(delta: np.ndarray) -> dict[str, float | None]:
        norm = np.linalg.norm(delta, axis=1)
        if not n or not np.isfinite(norm).all():
            return {"max": None, "time": None}
        k = int(np.argmax(norm))
        return {"max": float(f"{norm[k]:.10g}"), "time": float(f"{t[k]:.10g}")}

    return {
        "position": {v: peak(b.true_positions(v)[:n] - a.true_positions(v)[:n])
                     for v in a.vehicles},
        "formation_error": {f: peak(formation_error(b, f)[:n] - formation_error(a, f)[:n])
                            for f in a.followers},
    }
