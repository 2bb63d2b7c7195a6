"""Export a scenario as an SSP package, fly it in ECOS and with our master, compare.

``compressed(data, factor)`` (from ``short_flights``) moves every event of a scenario
``factor`` times earlier, so that a short flight passes them all.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from ecos_support import run_ecos

from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.loader import LoadedScenario, validate
from cosim_formation.ssp.compare import Difference, largest_difference
from cosim_formation.ssp.fmus import PackageFmus
from cosim_formation.ssp.loader import fly_ssp
from cosim_formation.ssp.package import write_ssp
from cosim_formation.ssp.system import SystemSpec, formation_system
from short_flights import compressed  # noqa: F401 - the tests import it from here

BAND = 1e-9


def loaded_from(data: dict[str, Any], path: Path, plants: dict[str, Path]) -> LoadedScenario:
    """A scenario from its content, each vehicle on the plant FMU of its file's name."""
    scenario = validate(data, source=str(path))
    return LoadedScenario(path=path, scenario=scenario,
                          plants={v.name: plants[Path(v.plant).stem] for v in scenario.vehicles})


def export(loaded: LoadedScenario, fmus: PackageFmus, out: Path) -> SystemSpec:
    """Write the package of ``loaded`` into ``out``; return its system."""
    system = formation_system(loaded, fmus=fmus)
    write_ssp(system, out)
    return system


def ecos_difference(system: SystemSpec, ssp: Path, record, *,
                    parameter_set: str | None = "initialValues") -> Difference:
    """ECOS flies the package at its base step; every signal against the record.

    ``parameter_set=None``: ECOS applies no parameter set, every FMU flies on its own
    defaults.
    """
    names = sorted(set(system.signals.values()))
    steps = round(system.stop_time / system.step)
    rows = run_ecos({"ssp": ssp}, parameters=None, inputs=None, step=system.base_step,
                    n_steps=steps * system.sub_steps,
                    outputs=[f"{c}::{v}" for c, v in names],
                    parameter_set=parameter_set)[::system.sub_steps]
    columns = {n: rows[:, i] for i, n in enumerate(names)}
    return largest_difference(system, record, lambda c, v: columns[(c, v)])


def master_difference(system: SystemSpec, ssp: Path, record) -> Difference:
    """Our master flies the package; every signal against the record."""
    from cosim_formation.fmu.description import port_name

    result = fly_ssp(ssp, every=system.sub_steps)
    return largest_difference(system, record,
                              lambda c, v: np.asarray(result[f"{c}.{port_name(v)}"]))


def scenario_record(loaded: LoadedScenario):
    """Our master flying the scenario itself: the record."""
    record, _, _, error = fly(loaded)
    assert error is None, error
    return record


def plant_positions(record) -> list[str]:
    """The names of every vehicle's position as its plant has it (``vehicle.plant_x`` ...)."""
    return [f"{v}.plant_{a}" for v in record.vehicles for a in "xyz"]


def fmpy_ssp_difference(system: SystemSpec, ssp: Path, record,
                        signals: list[str] | None = None) -> Difference:
    """fmpy's ``simulate_ssp`` flies the package with no parameter set; the signals.

    fmpy steps every FMU once per step h and copies the connections once, after the
    steps; its row of time t_k holds what the FMUs give after the step from t_k, so it is
    compared with the record at t_k+1 (t_1 .. the stop time). ``signals``: the names to
    compare (default: every signal the package has).
    """
    from fmpy.ssp.simulation import simulate_ssp

    rows = simulate_ssp(str(ssp), stop_time=system.stop_time, step_size=system.step)
    n = round(system.stop_time / system.step)
    assert len(rows) >= n, (len(rows), n)
    worst = Difference(0.0, "", 0.0, 0)
    compared = 0
    for name, (component, variable) in system.signals.items():
        if name not in record.signals or (signals is not None and name not in signals):
            continue
        theirs = np.asarray(rows[f"{component}.{variable}"][:n], dtype=float)
        gap = np.abs(theirs - np.asarray(record.signals[name][1:n + 1], dtype=float))
        gap[~np.isfinite(gap)] = np.inf
        compared += 1
        k = int(np.argmax(gap))
        if gap[k] >= worst.error:
            worst = Difference(float(gap[k]), name, float(record.time[k + 1]), 0)
    return Difference(worst.error, worst.signal, worst.time, compared)
