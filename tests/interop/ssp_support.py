"""Export a scenario as an SSP package, fly it in ECOS and with our master, compare.

``compressed(data, factor)`` moves every event of a scenario (command term starts,
stops, durations and waypoint times, geometry switches, disturbance starts and
durations, down windows) ``factor`` times earlier, so that a short flight passes them all.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from ecos_support import run_ecos

from cosim_formation.scenario import fly
from cosim_formation.scenario.loader import LoadedScenario, validate
from cosim_formation.ssp.blocks import BlockFmus
from cosim_formation.ssp.compare import Difference, largest_difference
from cosim_formation.ssp.loader import fly_ssp
from cosim_formation.ssp.package import write_ssp
from cosim_formation.ssp.system import SystemSpec, formation_system

BAND = 1e-9


def compressed(data: dict[str, Any], factor: float) -> dict[str, Any]:
    """The scenario's content with every event time divided by ``factor``."""
    def scale(table: dict[str, Any], *keys: str) -> None:
        for key in keys:
            value = table.get(key)
            if isinstance(value, list):
                table[key] = [v / factor for v in value]
            elif isinstance(value, int | float):
                table[key] = value / factor

    for axis in "xyz":
        for term in data["command"].get(axis, []):
            scale(term, "start", "stop", "duration", "times")
    for switch in data.get("formation", {}).get("switches", []):
        scale(switch, "time")
    for kind in ("input", "output"):
        for item in data.get("disturbances", {}).get(kind, []):
            scale(item, "start", "duration")
    for link in data.get("links", []):
        for window in link.get("down", []):
            scale(window, "start", "end")
    return data


def loaded_from(data: dict[str, Any], path: Path, plants: dict[str, Path]) -> LoadedScenario:
    """A scenario from its content, each vehicle on the plant FMU of its file's name."""
    scenario = validate(data, source=str(path))
    return LoadedScenario(path=path, scenario=scenario,
                          plants={v.name: plants[Path(v.plant).stem] for v in scenario.vehicles})


def export(loaded: LoadedScenario, controllers: dict[str, Path], out: Path) -> SystemSpec:
    """Write the package of ``loaded`` into ``out``; return its system."""
    blocks = BlockFmus()
    try:
        system = formation_system(loaded, controllers=controllers, blocks=blocks)
        write_ssp(system, out)
    finally:
        blocks.close()
    return system


def ecos_difference(system: SystemSpec, ssp: Path, record) -> Difference:
    """ECOS flies the package at its base step; every signal against the record."""
    names = sorted(set(system.signals.values()))
    steps = round(system.stop_time / system.step)
    rows = run_ecos({"ssp": ssp}, parameters=None, inputs=None, step=system.base_step,
                    n_steps=steps * system.sub_steps,
                    outputs=[f"{c}::{v}" for c, v in names])[::system.sub_steps]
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
