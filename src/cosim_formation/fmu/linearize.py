"""Linearise an FMU about an operating point: through Model Exchange, or Co-Simulation.

Model Exchange (:func:`linearize_fmu`): the FMU is initialised with the given start values
and inputs, and at that point

    d(dx) = A dx + B du,    dy = C dx + D du

is read off ``fmi2GetDirectionalDerivative`` when the FMU provides it, else by central
finite differences of ``fmi2GetDerivatives`` and the outputs (states moved with
``fmi2SetContinuousStates``, inputs with ``fmi2SetReal``). The states are the FMU's
continuous states in its order (the ``Derivatives`` of its ``ModelStructure``), so an FMU
with internal states (rotor speeds, body rates) gives n > 12; mapping the result onto the
paper's twelve states is done by :mod:`cosim_formation.control.from_plant`.

Co-Simulation only (:func:`linearize_plant_cs`: a plant about hover, through saved and
restored states): a Co-Simulation FMU gives no derivatives, so they are measured over
short steps: from a state saved with ``fmi2GetFMUstate`` / ``fmi3GetFMUState`` (restored
after each measurement), the plant is stepped by delta, delta and 2 delta (delta =
:data:`CS_STEP`) and the time derivative of the twelve interface outputs (the plant's
states) is the second-order one-sided difference, Richardson-extrapolated over delta and
2 delta (an error of order delta^3). Then, by central differences:

- B: the inputs u1..u4 moved by +-:data:`CS_FD_STEP` from the saved hover state;
- A: each state moved by +-:data:`CS_FD_STEP` * max(1, |value|) at initialisation (through
  its start value when the output is settable, else the parameter ``x0``/``y0``/``z0`` for
  a position), the instance reset and initialised again; the column is divided by the
  perturbation measured on the outputs, and a perturbation that moves another state is
  refused.

The FMU's integrator runs at the relative tolerance :data:`CS_TOLERANCE` (set up with the
experiment). An FMU that cannot save its state is refused, saying so. The result has
C = I and D = 0 (the outputs are the states): hidden states of a higher-fidelity plant
are seen only through the outputs.

Both routes return a :class:`Linearization`; :func:`linearize_plant` takes the one a plant
offers.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Literal

import numpy as np
from fmpy.model_description import ModelDescription, ModelVariable

from cosim_formation.errors import FMUError
from cosim_formation.fmu import extracted
from cosim_formation.fmu.description import (
    REAL_TYPES,
    check_binary,
    load_description,
    settable,
    variables_by_name,
)
from cosim_formation.fmu.isolation import by_policy
from cosim_formation.fmu.model_exchange import MESlave2
from cosim_formation.fmu.plant import INPUTS, OUTPUTS, WIND, check_plant_interface, fmu_start_values
from cosim_formation.fmu.plant_map import PlantMap
from cosim_formation.fmu.slave import Slave
from cosim_formation.fmu.slave_factory import make_slave

Method = Literal["auto", "directional", "finite-differences"]

#: Model Exchange: relative step of the central differences (this times max(1, |value|))
FD_STEP = 1e-6
#: Co-Simulation: the short step over which derivatives are measured, s
CS_STEP = 1e-3
#: Co-Simulation: relative size of the finite-difference perturbations
CS_FD_STEP = 1e-5
#: Co-Simulation: the relative tolerance of the FMU's integrator during the measurements
CS_TOLERANCE = 1e-12
#: a state moved by a perturbation of another one by more than this (relative): refused
CROSS_TALK = 1e-6
#: the parameter that sets each position's initial value
POSITION_PARAMETERS = {"x": "x0", "y": "y0", "z": "z0"}


@dataclasses.dataclass(frozen=True)
class Linearization:
    """An FMU's linearisation ``d(dx) = A dx + B du``, ``dy = C dx + D du`` at a point.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        Shapes (n, n), (n, m), (p, n), (p, m), in the FMU's SI units.
    state_names, input_names, output_names : tuple of str
        Names of the n states, m inputs and p outputs.
    x0, u0, y0 : numpy.ndarray
        The operating point: states (n,), inputs (m,), outputs (p,).
    dx0 : numpy.ndarray
        The state derivatives there (n,); zero at an equilibrium.
    method : str
        How the matrices were obtained: ``"directional"`` or ``"finite-differences"``
        (Model Exchange), ``"cs-finite-differences"`` (Co-Simulation).

    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    dx0: np.ndarray
    method: str


def linearize_fmu(
    path: str | os.PathLike[str],
    *,
    inputs: Sequence[str],
    outputs: Sequence[str],
    start: Mapping[str, float] | None = None,
    method: Method = "auto",
) -> Linearization:
    """Linearise an FMI 2.0 Model Exchange FMU at its initial state.

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file; it must have a Model Exchange interface.
    inputs, outputs : sequence of str
        Names of the real inputs (columns of B, D) and outputs (rows of C, D).
    start : mapping of str to float, optional
        Start values set before initialisation: parameters, initial states, the inputs'
        operating values (inputs not given keep their start values).
    method : {"auto", "directional", "finite-differences"}
        ``"auto"`` uses directional derivatives when the FMU provides them.

    Returns
    -------
    Linearization

    Raises
    ------
    FMUError
        The file is not an FMI 2.0 Model Exchange FMU, a name is missing or not a real of
        the expected causality, directional derivatives are asked for but not provided,
        or an FMI call fails.

    """
    path = Path(path)
    md = load_description(path)
    if md.fmiVersion != "2.0":
        raise FMUError(f"{path.name}: FMI version {md.fmiVersion!r}; linearisation needs 2.0")
    if md.modelExchange is None:
        raise FMUError(f"{path.name}: no Model Exchange interface; linearisation needs one")
    variables = variables_by_name(md)
    in_vars = [_variable(md, variables, n, ("input",)) for n in inputs]
    out_vars = [_variable(md, variables, n, ("output", "local")) for n in outputs]
    start_vars = [(_variable(md, variables, n, ("parameter", "input", "local", "output")),
                   float(v)) for n, v in (start or {}).items()]
    provides = bool(md.modelExchange.providesDirectionalDerivative)
    if method == "directional" and not provides:
        raise FMUError(f"{path.name}: the FMU does not provide directional derivatives")
    use = "directional" if method != "finite-differences" and provides else "finite-differences"
    isolation = by_policy(md, path)  # an FMU of another tool: in a host process
    unzip, release = extracted.acquire(path, shareable=False)
    slave = MESlave2(block=path.stem, description=md, unzip_dir=unzip, isolation=isolation)
    try:
        slave.instantiate()
        slave.initialize(t0=0.0, tolerance=None, values=start_vars)
        return _linearize(slave, in_vars, out_vars, method=use)
    finally:
        slave.free()
        release()


def linearize_plant(
    path: str | os.PathLike[str],
    *,
    start: Mapping[str, float] | None = None,
    method: Method = "auto",
    mapping: PlantMap | None = None,
) -> Linearization:
    """Linearise a plant FMU about hover: inputs u1..u4, the twelve interface outputs.

    The operating point is the plant's initial state with u1 = u2 = u3 = u4 = 0 and no
    wind (the inputs' start values are overridden), at rest and level. A plant with no
    Model Exchange interface is linearised through its Co-Simulation interface by
    :func:`linearize_plant_cs` (``method`` is then not
    used).

    Parameters
    ----------
    path : path-like
        A plant FMU that offers the plant interface and Model Exchange.
    start : mapping of str to float, optional
        Further start values, e.g. ``{"m": 2.0}``.
    method : {"auto", "directional", "finite-differences"}
        See :func:`linearize_fmu`.
    mapping : PlantMap, optional
        The plant's own names, gains and offsets
        (:mod:`~cosim_formation.fmu.plant_map`); the result is on the interface
        (``start`` by interface name).

    Returns
    -------
    Linearization
        B of shape (n, 4) for [u1 u2 u3 u4], C of shape (12, n) in the paper's state order
        x, vx, y, vy, z, vz, psi, dpsi, theta, dtheta, phi, dphi.

    """
    mapping = mapping or PlantMap()
    md = load_description(path)
    if md.modelExchange is None:
        return on_interface(linearize_plant_cs(path, start=start, mapping=mapping), mapping)
    lin = linearize_fmu(path, inputs=[mapping.fmu_name(n) for n in INPUTS],
                        outputs=[mapping.fmu_name(n) for n in OUTPUTS],
                        start=hover_start(variables_by_name(md), mapping, start),
                        method=method)
    return on_interface(lin, mapping)


def hover_start(variables: Mapping[str, ModelVariable], mapping: PlantMap,
                start: Mapping[str, float] | None) -> dict[str, float]:
    """Start values by FMU name: u1..u4 = 0 and no wind (those it has), then ``start``'s."""
    hover = {mapping.fmu_name(n): mapping.entry(n).to_fmu(0.0) for n in (*INPUTS, *WIND)
             if n not in mapping.absent and mapping.fmu_name(n) in variables}
    return {**hover, **fmu_start_values(start, mapping)}


def on_interface(lin: Linearization, mapping: PlantMap) -> Linearization:
    """A linearisation in the FMU's names and units moved onto the plant interface.

    With interface = gain * FMU + offset for the inputs (u) and outputs (y):
    B' = B diag(1/g_u), C' = diag(g_y) C, D' = diag(g_y) D diag(1/g_u); the states are
    the FMU's own.
    """
    if not mapping.entries:
        return lin
    gu = np.array([mapping.entry(n).gain for n in INPUTS])
    ou = np.array([mapping.entry(n).offset for n in INPUTS])
    gy = np.array([mapping.entry(n).gain for n in OUTPUTS])
    oy = np.array([mapping.entry(n).offset for n in OUTPUTS])
    return dataclasses.replace(
        lin, B=lin.B / gu, C=gy[:, None] * lin.C, D=gy[:, None] * lin.D / gu,
        input_names=tuple(INPUTS), output_names=tuple(OUTPUTS),
        u0=gu * lin.u0 + ou, y0=gy * lin.y0 + oy)


def _variable(md: ModelDescription, variables: Mapping[str, ModelVariable], name: str,
              causalities: tuple[str, ...]) -> ModelVariable:
    var = variables.get(name)
    if var is None or var.causality not in causalities or var.type not in REAL_TYPES:
        offered = [v.name for v in md.modelVariables if v.causality in causalities]
        raise FMUError(f"{md.modelName}: no real {'/'.join(causalities)} variable {name!r} "
                       f"(offered: {offered})")
    return var


def _linearize(slave: MESlave2, inputs: Sequence[ModelVariable],
               outputs: Sequence[ModelVariable], *, method: str) -> Linearization:
    """The matrices at the initialised slave's point, by ``method``."""
    states = [d.variable.derivative for d in slave.md.derivatives]
    get_u = slave.getter("Real", [v.valueReference for v in inputs], len(inputs))
    get_y = slave.getter("Real", [v.valueReference for v in outputs], len(outputs))
    x0, u0 = slave.states(0.0), np.array(get_u(), dtype=float)
    dx0, y0 = slave.derivatives(0.0), np.array(get_y(), dtype=float)
    if method == "directional":
        jac = _directional(slave, states, inputs, outputs)
    else:
        jac = _finite_differences(slave, inputs, get_y, x0, u0)
    n = len(states)
    return Linearization(
        A=jac[:n, :n], B=jac[:n, n:], C=jac[n:, :n], D=jac[n:, n:],
        state_names=tuple(v.name for v in states),
        input_names=tuple(v.name for v in inputs),
        output_names=tuple(v.name for v in outputs),
        x0=x0, u0=u0, y0=y0, dx0=dx0, method=method,
    )


def _directional(slave: MESlave2, states: Sequence[ModelVariable],
                 inputs: Sequence[ModelVariable],
                 outputs: Sequence[ModelVariable]) -> np.ndarray:
    """d[dx; y]/d[x; u], one directional derivative per column."""
    derivatives = [d.variable for d in slave.md.derivatives]
    unknowns = [v.valueReference for v in (*derivatives, *outputs)]
    knowns = [v.valueReference for v in (*states, *inputs)]
    jac = np.zeros((len(unknowns), len(knowns)))
    for j in range(len(knowns)):
        seed = [0.0] * len(knowns)
        seed[j] = 1.0
        jac[:, j] = slave.directional_derivative(unknowns, knowns, seed)
    return jac


def _finite_differences(slave: MESlave2, inputs: Sequence[ModelVariable],
                        get_y: Callable[[], list], x0: np.ndarray,
                        u0: np.ndarray) -> np.ndarray:
    """d[dx; y]/d[x; u] by central differences, restoring the point after each."""
    def evaluate() -> np.ndarray:
        return np.concatenate([slave.derivatives(0.0), get_y()])

    columns = []
    for j in range(len(x0)):
        h = FD_STEP * max(1.0, abs(x0[j]))
        sides = []
        for sign in (1.0, -1.0):
            x = x0.copy()
            x[j] += sign * h
            slave.set_continuous_states(0.0, x)
            sides.append(evaluate())
        columns.append((sides[0] - sides[1]) / (2 * h))
    slave.set_continuous_states(0.0, x0)
    for j, var in enumerate(inputs):
        put = slave.setter("Real", [var.valueReference], 1)
        h = FD_STEP * max(1.0, abs(u0[j]))
        sides = []
        for sign in (1.0, -1.0):
            put([u0[j] + sign * h])
            sides.append(evaluate())
        put([u0[j]])
        columns.append((sides[0] - sides[1]) / (2 * h))
    return np.column_stack(columns)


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
    base = hover_start(variables, mapping, start)
    states = [on(n) for n in OUTPUTS]
    inputs = [on(n) for n in INPUTS]
    routes = {on(n): _route(n, variables, path, mapping) for n in OUTPUTS}
    isolation = by_policy(md, path)
    unzip, release = extracted.acquire(path, shareable=False)
    slave = make_slave(block=path.stem.replace(".", "_"), description=md, unzip_dir=unzip,
                       isolation=isolation)
    try:
        slave.instantiate()
        return _measure(slave, variables, base, routes, states, inputs)
    finally:
        try:
            slave.terminate(0.0)
        finally:
            slave.free()
            release()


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
        slave.initialize(t0=0.0, tolerance=CS_TOLERANCE,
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
        for t, h in ((0.0, CS_STEP), (CS_STEP, CS_STEP), (2 * CS_STEP, 2 * CS_STEP)):
            slave.do_step(t, h)
            ys.append(outputs())
        slave.set_state(saved)
        y1, y2, y4 = ys
        f1 = (4 * y1 - 3 * y0 - y2) / (2 * CS_STEP)
        f2 = (4 * y2 - 3 * y0 - y4) / (4 * CS_STEP)
        return (4 * f1 - f2) / 3, y0

    init(base)
    dx0, x0 = derivative()
    B = np.column_stack([_input_column(slave, variables, real, name, float(base[name]),
                                       derivative) for name in inputs])
    columns = []
    for j, state in enumerate(states):
        route = routes[state]
        nominal = float(base.get(route, variables[route].start or 0.0))
        h = CS_FD_STEP * max(1.0, abs(nominal))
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
    h = CS_FD_STEP * max(1.0, abs(value))
    sides = []
    for sign in (1.0, -1.0):
        put([value + sign * h])
        sides.append(derivative()[0])
    put([value])
    return (sides[0] - sides[1]) / (2 * h)
