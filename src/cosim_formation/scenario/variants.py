"""A scenario flown at another macro step, and what its flights are compared by.

Used by the error estimate of a run (:mod:`cosim_formation.scenario.estimate`) and by the
convergence study (:mod:`cosim_formation.accuracy.convergence`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cosim_formation.errors import ScenarioError
from cosim_formation.scenario.loader import LoadedScenario, validate
from cosim_formation.scenario.schema import WHOLE_STEPS

#: the theoretical order of the sampled loop against the continuous one: inputs held
#: over each step (zero-order hold), forward (Jacobi) or backward (Gauss-Seidel) Euler
#: for the follower integrators
THEORETICAL_ORDER = 1.0
#: the recorded signals of a vehicle's plant position
POSITIONS = ("plant_x", "plant_y", "plant_z")


def variant(loaded: LoadedScenario, *, step: float, algorithm: str,
            stop_time: float | None = None) -> LoadedScenario:
    """The scenario flown at ``step`` with ``algorithm``, recording the plant positions.

    Raises
    ------
    ScenarioError
        When a link delay or the stop time is not a whole number of ``step``.

    """
    sc = loaded.scenario
    stop = sc.simulation.stop_time if stop_time is None else float(stop_time)
    problems = []
    for i, link in enumerate(sc.links):
        for key in ("delay_states", "delay_outputs"):
            if not whole_steps(getattr(link, key), step):
                problems.append(f"links[{i}].{key}: {getattr(link, key)} s is not a whole "
                                f"number of steps of {step} s (allowed: steps that divide "
                                "every delay)")
    if problems:
        raise ScenarioError(f"{loaded.path}: step {step} s:\n" + "\n".join(
            f"  {p}" for p in problems))
    data = sc.model_dump(mode="python")
    data["simulation"].update(step=float(step), stop_time=stop, algorithm=algorithm,
                              record=[f"{v.name}.{s}" for v in sc.vehicles
                                      for s in POSITIONS], record_every=1)
    settle = (data.get("report") or {}).get("settle_time")
    if settle is not None and settle > stop:  # positions are compared, not statistics
        data["report"]["settle_time"] = stop
    scenario = validate(data, source=f"{loaded.path} at step {step} s")
    return LoadedScenario(path=loaded.path, scenario=scenario, plants=dict(loaded.plants))


def whole_steps(value: float, step: float) -> bool:
    """Whether ``value`` is a whole number of ``step`` (relative tolerance ``WHOLE_STEPS``)."""
    n = value / step
    return abs(n - round(n)) <= WHOLE_STEPS * max(1.0, n)


def positions(record: Any, vehicles: Sequence[str]) -> np.ndarray:
    """Plant positions of every vehicle, shape (n, len(vehicles), 3), m."""
    return np.stack([record.stack(v, POSITIONS) for v in vehicles], axis=1)
