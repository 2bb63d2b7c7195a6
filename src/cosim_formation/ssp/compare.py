"""A package's flight against our master's flight of the scenario, signal by signal.

The package knows which of the scenario's named signals (``vehicle.signal``:
states, positions, inputs, PWM values, commands, separations, integrators, the leader's
data as received and its ages, predictions) it has, and where
(:attr:`~cosim_formation.ssp.system.SystemSpec.signals`); :func:`largest_difference`
compares every one of them that the scenario's record holds, at every recorded time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cosim_formation.report.record import FlightRecord
from cosim_formation.ssp.system import SystemSpec


@dataclass(frozen=True)
class Difference:
    """The largest absolute difference of a comparison.

    Attributes
    ----------
    error : float
        The difference (inf when one side is NaN and the other not).
    signal : str
        Where (``vehicle.signal``).
    time : float
        When, s.
    compared : int
        Signals compared.

    """

    error: float
    signal: str
    time: float
    compared: int


def largest_difference(system: SystemSpec, record: FlightRecord,
                       values: Callable[[str, str], np.ndarray]) -> Difference:
    """Compare the package's signals with the scenario's record.

    Parameters
    ----------
    system : SystemSpec
        The package (its signal map and step).
    record : FlightRecord
        Our master's flight of the scenario.
    values : callable
        ``values(component, variable)`` -> the package's values at t_k = k h, k = 0..,
        shape (n_steps + 1,).

    Returns
    -------
    Difference

    """
    rows = np.rint(np.asarray(record.time) / system.step).astype(int)
    worst = Difference(0.0, "", 0.0, 0)
    compared = 0
    for name, (component, variable) in system.signals.items():
        if name not in record.signals:
            continue
        theirs = np.asarray(values(component, variable), dtype=float).reshape(-1)[rows]
        ours = np.asarray(record.signals[name], dtype=float)
        error = np.abs(theirs - ours)
        error[np.isnan(theirs) != np.isnan(ours)] = np.inf
        error[np.isnan(theirs) & np.isnan(ours)] = 0.0
        compared += 1
        k = int(np.argmax(error))
        if error[k] >= worst.error:
            worst = Difference(float(error[k]), name, float(record.time[k]), 0)
    return Difference(worst.error, worst.signal, worst.time, compared)
