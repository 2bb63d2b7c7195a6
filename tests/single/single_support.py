"""Fly a scenario FMU in fmpy and the scenario with our master; compare every signal.

``COSIM_FMU_FULL=1`` flies the shipped scenarios for their whole stop time (and the
tests rebuild every FMU from its sources); by default they fly ``short_flights``.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.loader import LoadedScenario
from short_flights import short

BAND = 1e-9
REPO = Path(__file__).resolve().parents[2]
SHIPPED = sorted((REPO / "scenarios").glob("*.toml"))
FULL = os.environ.get("COSIM_FMU_FULL", "") == "1"


def scenario_data(path: Path) -> dict:
    """The content of a shipped scenario, short unless ``COSIM_FMU_FULL=1``."""
    data = tomllib.loads(path.read_text())
    return data if FULL else short(data)


@dataclass(frozen=True)
class Difference:
    """The largest difference over every recorded signal."""

    error: float
    signal: str
    time: float
    compared: int

    def __str__(self) -> str:
        return (f"largest difference {self.error:.3g} ({self.signal} at t = {self.time:.10g} "
                f"s) over {self.compared} signals")


def master_record(loaded: LoadedScenario):
    """Our master flying the scenario: its record."""
    record, _, _, error = fly(loaded)
    assert error is None, error
    return record


def fmpy_rows(fmu: Path, loaded: LoadedScenario, start_values=None) -> np.ndarray:
    """fmpy's simulate_fmu on the FMU, every output at every step of the scenario."""
    from fmpy import simulate_fmu

    sim = loaded.scenario.simulation
    return simulate_fmu(str(fmu), stop_time=sim.stop_time, output_interval=sim.step,
                        start_values=start_values or {})


def difference(rows: np.ndarray, record) -> Difference:
    """Each signal of the record that the FMU outputs against it, at every step."""
    assert len(rows) == len(record.time), (len(rows), len(record.time))
    np.testing.assert_allclose(rows["time"], record.time, rtol=0, atol=1e-9)
    worst = Difference(0.0, "", 0.0, 0)
    for name, values in record.signals.items():
        if name not in rows.dtype.names:  # not an output of the FMU
            continue
        gap = np.abs(rows[name] - values)
        k = int(np.argmax(gap))
        error = float(gap[k]) if np.all(np.isfinite(gap)) else math.inf
        if error > worst.error or not worst.signal:
            worst = Difference(error, name, float(record.time[k]), worst.compared)
        worst = Difference(worst.error, worst.signal, worst.time, worst.compared + 1)
    return worst
