"""An error estimate for one run: the same flight at half the step.

For a co-simulation whose error against the continuous loop is ``e(h) ~ C h^p`` (p = 1
here: inputs held over the step, Euler integrators; see
:mod:`cosim_formation.accuracy.convergence`), the flights at h and h/2 differ by
``C h^p (1 - 2^-p)``, so Richardson's estimate of the error of the flight at h is

    e(h) ~ (p_h - p_{h/2}) * 2^p / (2^p - 1)        (= 2 (p_h - p_{h/2}) for p = 1)

at the communication points of the flight at h. Per vehicle it gives the largest
Euclidean plant-position error and when it occurs. The link delays must be whole numbers
of the step, so that the flight at h/2 has the same delays.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim_formation.errors import ScenarioError
from cosim_formation.report.record import FlightRecord
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.loader import LoadedScenario
from cosim_formation.scenario.variants import POSITIONS, THEORETICAL_ORDER, positions, variant


def check_estimable(loaded: LoadedScenario) -> None:
    """Raise before anything runs when the flight at h/2 would change the delays.

    Raises
    ------
    ScenarioError
        Naming each link delay that is not a whole number of steps.

    """
    sc = loaded.scenario
    variant(loaded, step=sc.simulation.step, algorithm=sc.simulation.algorithm)


def estimate_error(loaded: LoadedScenario, record: FlightRecord) -> dict[str, Any]:
    """Estimate the position error of a complete run from the same flight at h/2.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario that was flown.
    record : FlightRecord
        Its record (the plant positions of every step are used when recorded; otherwise
        the flight at h is flown again, recording them).

    Returns
    -------
    dict
        For summary.json: ``method``, ``order``, ``step``, ``half_step`` and per vehicle
        ``position_error`` (m), ``time`` (s) and ``difference_half_step`` (m).

    Raises
    ------
    ScenarioError
        When a delay is not a whole number of steps, or the flight at h/2 fails.

    """
    sc = loaded.scenario
    h, algorithm = sc.simulation.step, sc.simulation.algorithm
    vehicles = [v.name for v in sc.vehicles]
    coarse = record
    if sc.simulation.record_every != 1 or any(
            f"{v}.{s}" not in record.signals for v in vehicles for s in POSITIONS):
        coarse, _, _, error = fly(variant(loaded, step=h, algorithm=algorithm))
        if error is not None:
            raise ScenarioError(f"--estimate-error: the flight at h = {h} s failed: {error}")
    fine, _, _, error = fly(variant(loaded, step=h / 2, algorithm=algorithm))
    if error is not None:
        raise ScenarioError(f"--estimate-error: the flight at h/2 = {h / 2} s failed: {error}")
    p_h, p_half = positions(coarse, vehicles), positions(fine, vehicles)[::2]
    n = min(len(p_h), len(p_half))
    diff = np.linalg.norm(p_h[:n] - p_half[:n], axis=2)
    factor = 2.0 ** THEORETICAL_ORDER / (2.0 ** THEORETICAL_ORDER - 1.0)
    result: dict[str, Any] = {
        "method": "step halving: the same flight at h/2, Richardson's estimate "
                  f"{factor:g} |p_h - p_h/2| for order {THEORETICAL_ORDER:g}",
        "order": THEORETICAL_ORDER, "step": h, "half_step": h / 2, "vehicles": {}}
    for j, v in enumerate(vehicles):
        k = int(np.argmax(diff[:, j]))
        result["vehicles"][v] = {"position_error": float(factor * diff[k, j]),
                                 "time": float(coarse.time[k]),
                                 "difference_half_step": float(diff[k, j])}
    return result
