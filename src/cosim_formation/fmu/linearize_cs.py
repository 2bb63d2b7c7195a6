"""Linearise a Co-Simulation-only plant FMU about hover through saved and restored states.

A Co-Simulation FMU gives no derivatives, so they are measured over short steps: from a
state saved with ``fmi2GetFMUstate`` / ``fmi3GetFMUState`` (restored after each
measurement), the plant is stepped by delta, delta and 2 delta (delta = :data:`STEP`) and
the time derivative of the twelve interface outputs (the plant's states) is the
second-order one-sided difference, Richardson-extrapolated over delta and 2 delta (an error
of order delta^3). Then, by central differences:

- B: the inputs u1..u4 moved by +-:data:`FD_STEP` from the saved hover state;
- A: each state moved by +-:data:`FD_STEP` * max(1, |value|) at initialisation (through its
  start value when the output is settable, else the parameter ``x0``/``y0``/``z0`` for a
  position), the instance reset and initialised again; the column is divided by the
  perturbation measured on the outputs, and a perturbation that moves another state is
  refused.

The FMU's integrator runs at the relative tolerance :data:`TOLERANCE` (set up with the
experiment). An FMU that cannot save its state is refused, saying so. The result has
C = I and D = 0 (the outputs are the states): hidden states of a higher-fidelity plant
are seen only through the outputs.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Mapping
from pathlib import Path

import fmpy
import numpy as np

from cosim_formation.errors import FMUError
from cosim_formation.fmu.description import (
    check_binary,
    load_description,
    settable,
    variables_by_name,
)
from cosim_formation.fmu.isolation import by_policy
from cosim_formation.fmu.linearization import Linearization
from cosim_formation.fmu.plant import check_plant_interface, fmu_start_values
from cosim_formation.fmu.plant_map import INPUTS, OUTPUTS, WIND, PlantMap
from cosim_formation.fmu.slave import Slave
from cosim_formation.fmu.slave_factory import make_slave

#: the short step over which derivatives are measured, s
STEP = 1e-3
#: relative size of the finite-difference perturbations
FD_STEP = 1e-5
#: the relative tolerance of the FMU's integrator during the measurements
TOLERANCE = 1e-12
#: a state moved by a perturbation of another one by more than this (relative): refused
CROSS_TALK = 1e-6
#: the parameter that sets each position's initial value
POSITION_PARAMETERS = {"x": "x0", "y": "y0", "z": "z0"}


def linearize_plant_cs(path: str | os.PathLike[str], *,
                       start: Mapping[str, float] | None = None,
                       mapping: PlantMap | None = None) -> Linearization:
    """Linearise a Co-Simulation plant FMU about hover (u = 0, at rest, no wind).

    Parameters
    ----------
    path : path-like
        A plant FMU with a Co-Simulation interface that can get and set its state.
    start : mapping of str to float, optional
        Further start values, e.g. ``{"m": 2.0}`` (by interface name).
    mapping : PlantMap, optional
        The plant's own names: the result is then in the FMU's names and units (states,
        inputs and outputs); :func:`~cosim_formation.fmu.linearize.on_interface` moves it
        onto the interface.

    Returns
    -------
    Linearization
        A (12, 12), B (12, 4) in the paper's state order, C = I, D = 0; ``method``
        ``"cs-finite-differences"``.

    Raises
    ------
    FMUError
        The FMU has no Co-Simulation interface, cannot save its state, lacks a name of the
        plant interface, or a state cannot be perturbed at initialisation.

    """
    path = Path(path)
    md = load_description(path)
    if md.coSimulation is None:
        raise FMUError(f"{path.name}: no Co-Simulation interface")
    if not getattr(md.coSimulation, "canGetAndSetFMUstate", False):
        raise FMUError(f"{path.name}: a Co-Simulation-only plant is linearised through saved "
                       "and restored FMU states, but this FMU cannot save its state "
                       "(canGetAndSetFMUstate is false)")
    mapping = mapping or PlantMap()
    check_plant_interface(md, where=path.name, mapping=mapping)
    check_binary(path, md, "cs")
    variables = variables_by_name(md)
    on = mapping.fmu_name
    hover = {on(n): mapping.entry(n).to_fmu(0.0) for n in (*INPUTS, *WIND)
             if n not in mapping.absent and on(n) in variables}
    base = {**hover, **fmu_start_values(start, mapping)}
    states = [on(n) for n in OUTPUTS]
    inputs = [on(n) for n in INPUTS]
    routes = {on(n): _route(n, variables, path, mapping) for n in OUTPUTS}
    unzip = fmpy.extract(str(path))
    slave = make_slave(block=path.stem.replace(".", "_"), description=md, unzip_dir=unzip,
                       isolation=by_policy(md, path))
    try:
        slave.instantiate()
        return _measure(slave, variables, base, routes, states, inputs)
    finally:
        try:
            slave.terminate(0.0)
        finally:
            slave.free()
            shutil.rmtree(unzip, ignore_errors=True)


def _route(state: str, variables: Mapping, path: Path, mapping: PlantMap) -> str:
    """The FMU variable whose start value sets interface ``state`` at initialisation."""
    name = mapping.fmu_name(state)
    if settable(variables[name]):
        return name
    param = POSITION_PARAMETERS.get(state)
    param = mapping.fmu_name(param) if param is not None else None
    if param is not None and param in variables and settable(variables[param]):
        return param
    raise FMUError(f"{path.name}: the initial value of state {name!r} cannot be set (it has "
                   "no start value to set), so the plant cannot be linearised through its "
                   "Co-Simulation interface")


def _measure(slave: Slave, variables: Mapping, base: Mapping[str, float],
             routes: Mapping[str, str], states: list[str],
             inputs: list[str]) -> Linearization:
    real = variables[states[0]].type
    get_y: Callable[[], list] | None = None

    def init(values: Mapping[str, float]) -> None:
        nonlocal get_y
        if slave.initialized:
            slave.reset(0.0)
        slave.initialize(t0=0.0, tolerance=TOLERANCE,
                         values=[(variables[n], float(v)) for n, v in values.items()])
        get_y = slave.getter(real, [variables[n].valueReference for n in states],
                             len(states))

    def outputs() -> np.ndarray:
        if get_y is None:
            raise FMUError(f"block {slave.block!r}: outputs read before the slave was "
                           "initialised")
        return np.array(get_y(), dtype=float)

    def derivative() -> tuple[np.ndarray, np.ndarray]:
        saved = slave.get_state()
        y0 = outputs()
        ys = []
        for t, h in ((0.0, STEP), (STEP, STEP), (2 * STEP, 2 * STEP)):
            slave.do_step(t, h)
            ys.append(outputs())
        slave.set_state(saved)
        y1, y2, y4 = ys
        f1 = (4 * y1 - 3 * y0 - y2) / (2 * STEP)
        f2 = (4 * y2 - 3 * y0 - y4) / (4 * STEP)
        return (4 * f1 - f2) / 3, y0

    init(base)
    dx0, x0 = derivative()
    B = np.column_stack([_input_column(slave, variables, real, name, float(base[name]),
                                       derivative) for name in inputs])
    columns = []
    for j, state in enumerate(states):
        route = routes[state]
        nominal = float(base.get(route, variables[route].start or 0.0))
        h = FD_STEP * max(1.0, abs(nominal))
        sides = []
        for sign in (1.0, -1.0):
            init({**base, route: nominal + sign * h})
            sides.append(derivative())
        (f_plus, x_plus), (f_minus, x_minus) = sides
        moved = x_plus - x_minus
        others = np.delete(moved, j)
        if moved[j] == 0 or np.abs(others).max() > CROSS_TALK * abs(moved[j]):
            raise FMUError(f"setting {route!r} does not move state {state!r} alone "
                           f"(moved {dict(zip(states, moved.round(12), strict=True))})")
        columns.append((f_plus - f_minus) / moved[j])
    init(base)
    n = len(states)
    return Linearization(
        A=np.column_stack(columns), B=B, C=np.eye(n), D=np.zeros((n, len(inputs))),
        state_names=tuple(states), input_names=tuple(inputs), output_names=tuple(states),
        x0=x0, u0=np.array([float(base[n]) for n in inputs]), y0=x0, dx0=dx0,
        method="cs-finite-differences",
    )


def _input_column(slave: Slave, variables: Mapping, real: str, name: str, value: float,
                  derivative: Callable[[], tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    put = slave.setter(real, [variables[name].valueReference], 1)
    h = FD_STEP * max(1.0, abs(value))
    sides = []
    for sign in (1.0, -1.0):
        put([value + sign * h])
        sides.append(derivative()[0])
    put([value])
    return (sides[0] - sides[1]) / (2 * h)
