"""Convergence of the co-simulation with the macro step h, per master algorithm.

A scenario is flown at several steps (each link delay a whole number of every step, so
that the delays stay exact) and with each algorithm; every flight's plant positions are
compared at its communication points

- with the continuous reference (:mod:`cosim_formation.accuracy.reference`): the error
  of the co-simulation itself, ``max_k max_v |p_v(t_k) - p_v^ref(t_k)|`` (Euclidean, m);
- with the flight of the same algorithm at the finest step, at the common points (what
  a study without a reference would see).

The observed order is the least-squares slope of log(error) against log(h) over the
studied steps (and pairwise between neighbouring steps). With inputs held over each step
(zero-order hold) and forward (Jacobi) or backward (Gauss-Seidel) Euler for the follower
integrators, the theoretical order is 1.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import asdict, astuple, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.accuracy.reference import PLANTS, ContinuousLoop, Solution
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.loader import LoadedScenario
from cosim_formation.scenario.variants import (
    THEORETICAL_ORDER,
    positions,
    variant,
    whole_steps,
)

#: plant model names of our FMUs -> the reference's plant equations
PLANT_OF_MODEL = {"LinearHover": "linear", "Nonlinear": "nonlinear"}


@dataclass(frozen=True)
class Row:
    """One flight of the study.

    Attributes
    ----------
    algorithm : str
    step : float
        Macro step h, s.
    steps : int
        Number of steps of the flight.
    error_reference : float
        Largest position error against the continuous reference, m.
    time_reference : float
        When it occurs, s.
    vehicle_reference : str
        Whose it is.
    error_finest : float or None
        Largest position difference from the finest flight at the common points, m (None
        for the finest flight itself).
    order_reference : float or None
        Observed order against the next larger step (None for the largest).
    wall_time : float
        Seconds the flight took.

    """

    algorithm: str
    step: float
    steps: int
    error_reference: float
    time_reference: float
    vehicle_reference: str
    error_finest: float | None
    order_reference: float | None
    wall_time: float


@dataclass
class Study:
    """The whole study.

    Attributes
    ----------
    scenario : str
    plant : str
        Plant equations of the reference.
    stop_time : float
        s.
    rows : list of Row
        Per algorithm, from the largest step to the smallest.
    orders : dict of str to float
        Least-squares observed order against the reference, per algorithm.
    reference_wall_time : float
        Seconds the reference took.

    """

    scenario: str
    plant: str
    stop_time: float
    rows: list[Row] = field(default_factory=list)
    orders: dict[str, float] = field(default_factory=dict)
    reference_wall_time: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """Plain data for convergence.json."""
        return {"scenario": self.scenario, "plant": self.plant, "stop_time": self.stop_time,
                "theoretical_order": THEORETICAL_ORDER, "observed_order": self.orders,
                "reference_wall_time": self.reference_wall_time,
                "rows": [asdict(r) for r in self.rows]}

    def rows_of(self, algorithm: str) -> list[Row]:
        """The rows of one algorithm, largest step first."""
        return [r for r in self.rows if r.algorithm == algorithm]


def reference_plant(loaded: LoadedScenario, plant: str | None) -> str:
    """The plant equations of the reference: given, or those of every vehicle's FMU.

    Raises
    ------
    ScenarioError
        When ``plant`` is not known, or the FMUs are not all LinearHover or all Nonlinear
        and no plant was given.

    """
    if plant is not None:
        if plant not in PLANTS:
            raise ScenarioError(f"reference plant {plant!r} is not one of {PLANTS}")
        return plant
    from cosim_formation.fmu.description import load_description

    kinds = {}
    for v in loaded.scenario.vehicles:
        model = load_description(loaded.plants[v.name]).modelName
        kinds[v.name] = PLANT_OF_MODEL.get(model.rpartition(".")[2], model)
    found = set(kinds.values())
    if len(found) == 1 and found <= set(PLANTS):
        return found.pop()
    raise ScenarioError(
        f"{loaded.path}: vehicles fly {kinds}; the continuous reference has the equations of "
        f"LinearHover ('linear') and Nonlinear ('nonlinear'): give the reference plant "
        f"(allowed: {', '.join(PLANTS)})")


def error_against(solution: Solution, times: np.ndarray, flown: np.ndarray,
                  vehicles: Sequence[str]) -> tuple[float, float, str]:
    """Largest Euclidean position error of a flight against the reference: (m, s, vehicle)."""
    want = np.stack([solution.positions(v, times) for v in vehicles], axis=1)
    err = np.linalg.norm(flown - want, axis=2)
    k, j = np.unravel_index(int(np.argmax(err)), err.shape)
    return float(err[k, j]), float(times[k]), vehicles[int(j)]


def observed_order(steps: Sequence[float], errors: Sequence[float]) -> float:
    """Least-squares slope of log(error) against log(step)."""
    x, y = np.log(np.asarray(steps)), np.log(np.asarray(errors))
    return float(np.polyfit(x, y, 1)[0])


def run_study(loaded: LoadedScenario, *, steps: Sequence[float],
              algorithms: Sequence[str] = ("jacobi",), plant: str | None = None,
              stop_time: float | None = None) -> Study:
    """Fly the scenario at every step with every algorithm and compare.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    steps : sequence of float
        Macro steps, s (at least two); each must divide every link delay, and the
        finest must divide every other step.
    algorithms : sequence of str
        Master algorithms.
    plant : str, optional
        Plant equations of the reference (default: those of the vehicles' FMUs).
    stop_time : float, optional
        Fly a shorter flight, s (default: the scenario's).

    Returns
    -------
    Study

    Raises
    ------
    ScenarioError
        For steps that do not fit, a scenario without a continuous reference, or a
        flight that fails.

    """
    ordered = sorted({float(h) for h in steps}, reverse=True)
    if len(ordered) < 2:
        raise ScenarioError(f"convergence: give at least two different steps, got {steps}")
    finest = ordered[-1]
    coarse = [h for h in ordered if not whole_steps(h, finest)]
    if coarse:
        raise ScenarioError(f"convergence: the steps {coarse} s are not whole multiples of "
                            f"the finest step {finest} s (allowed: multiples of it)")
    kind = reference_plant(loaded, plant)
    flights = {(a, h): variant(loaded, step=h, algorithm=a, stop_time=stop_time)
               for a in algorithms for h in ordered}
    first = next(iter(flights.values()))
    vehicles = [v.name for v in first.scenario.vehicles]
    start = time.perf_counter()
    solution = ContinuousLoop(first, plant=kind).solve()
    study = Study(scenario=str(loaded.path), plant=kind,
                  stop_time=first.scenario.simulation.stop_time,
                  reference_wall_time=time.perf_counter() - start)
    for a in algorithms:
        _study_algorithm(study, a, ordered, flights, solution, vehicles)
    return study


def _study_algorithm(study: Study, algorithm: str, ordered: list[float],
                     flights: dict[tuple[str, float], LoadedScenario], solution: Solution,
                     vehicles: list[str]) -> None:
    flown = {}
    for h in ordered:
        start = time.perf_counter()
        record, _, _, error = fly(flights[(algorithm, h)])
        if error is not None:
            raise ScenarioError(f"convergence: the flight at step {h} s ({algorithm}) "
                                f"failed: {error}")
        flown[h] = (record.time, positions(record, vehicles), time.perf_counter() - start)
    finest = ordered[-1]
    _, p_fine, _ = flown[finest]
    previous = None
    for h in ordered:
        times, pos, wall = flown[h]
        err, when, who = error_against(solution, times, pos, vehicles)
        stride = round(h / finest)
        diff = None if h == finest else float(np.max(np.linalg.norm(
            pos - p_fine[::stride][:len(times)], axis=2)))
        order = None if previous is None else math.log(previous[1] / err) / math.log(
            previous[0] / h)
        study.rows.append(Row(algorithm=algorithm, step=h, steps=len(times) - 1,
                              error_reference=err, time_reference=when,
                              vehicle_reference=who, error_finest=diff,
                              order_reference=order, wall_time=wall))
        previous = (h, err)
    rows = study.rows_of(algorithm)
    study.orders[algorithm] = observed_order([r.step for r in rows],
                                             [r.error_reference for r in rows])


def step_for(study: Study, algorithm: str, *, target: float) -> dict[str, Any]:
    """The step that brings the error against the reference under ``target`` (m).

    Returns
    -------
    dict
        ``studied``: the largest studied step whose error is below target (None when
        none is); ``smallest_studied`` and its error; ``extrapolated``: the step the
        observed order predicts, h_min (target / e_min)^(1/order).

    """
    rows = study.rows_of(algorithm)
    below = [r for r in rows if r.error_reference < target]
    smallest = rows[-1]
    order = study.orders[algorithm]
    extrapolated = smallest.step * (target / smallest.error_reference) ** (1.0 / order) \
        if order > 0 else None
    return {"target": target, "studied": below[0].step if below else None,
            "error_at_studied": below[0].error_reference if below else None,
            "smallest_studied": smallest.step, "error_at_smallest": smallest.error_reference,
            "observed_order": order, "extrapolated": extrapolated}


def table_text(study: Study) -> str:
    """The rows as CSV text."""
    names = list(Row.__dataclass_fields__)
    lines = [",".join(names)]
    for r in study.rows:
        lines.append(",".join("" if v is None else (repr(v) if isinstance(v, float) else str(v))
                              for v in astuple(r)))
    return "\n".join(lines) + "\n"


def figure(study: Study, path: Path) -> Path:
    """Draw the log-log figure of the errors against h with the observed orders (PNG)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.6))
    ax = fig.add_subplot()
    for i, a in enumerate(study.orders):
        rows = study.rows_of(a)
        h = np.array([r.step for r in rows])
        color = f"C{i}"
        ax.loglog(h, [r.error_reference for r in rows], "o-", color=color,
                  label=f"{a}: vs continuous loop (order {study.orders[a]:.2f})")
        fine = [(r.step, r.error_finest) for r in rows if r.error_finest is not None]
        if fine:
            ax.loglog(*zip(*fine, strict=True), "s--", color=color, alpha=0.6,
                      label=f"{a}: vs finest step")
    rows = study.rows_of(next(iter(study.orders)))
    h = np.array([r.step for r in rows])
    guide = 0.5 * rows[0].error_reference * (h / h[0]) ** THEORETICAL_ORDER
    ax.loglog(h, guide, ":", color="gray", label=f"slope {THEORETICAL_ORDER:g} (theory)")
    ax.set_xlabel("macro step h [s]")
    ax.set_ylabel("largest position error [m]")
    ax.set_title(f"{Path(study.scenario).name}: {study.plant} plant, "
                 f"{study.stop_time:g} s", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
