"""Linearise an FMU about an operating point through its Model Exchange interface.

The FMU is initialised with the given start values and inputs, and at that point

    d(dx) = A dx + B du,    dy = C dx + D du

is read off ``fmi2GetDirectionalDerivative`` when the FMU provides it, else by central
finite differences of ``fmi2GetDerivatives`` and the outputs (states moved with
``fmi2SetContinuousStates``, inputs with ``fmi2SetReal``). The states are the FMU's
continuous states in its order (the ``Derivatives`` of its ``ModelStructure``), so an FMU
with internal states (rotor speeds, body rates) gives n > 12; mapping the result onto the
paper's twelve states is done by :mod:`cosim_formation.control.from_plant`.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Literal

import fmpy
import numpy as np
from fmpy.model_description import ModelDescription, ModelVariable

from cosim_formation.errors import FMUError
from cosim_formation.fmu.description import REAL_TYPES, load_description, variables_by_name
from cosim_formation.fmu.isolation import by_policy
from cosim_formation.fmu.linearization import Linearization
from cosim_formation.fmu.model_exchange import MESlave2
from cosim_formation.fmu.plant import INPUTS, OUTPUTS, WIND
from cosim_formation.fmu.plant_map import PlantMap

Method = Literal["auto", "directional", "finite-differences"]

#: Relative step of the central differences (the step is this times max(1, |value|)).
FD_STEP = 1e-6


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
    unzip = fmpy.extract(str(path))
    # an FMU of another tool: in a host process
    slave = MESlave2(block=path.stem, description=md, unzip_dir=unzip,
                     isolation=by_policy(md, path))
    try:
        slave.instantiate()
        slave.initialize(t0=0.0, tolerance=None, values=start_vars)
        return _linearize(slave, in_vars, out_vars, method=use)
    finally:
        slave.free()
        shutil.rmtree(unzip, ignore_errors=True)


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
    :func:`~cosim_formation.fmu.linearize_cs.linearize_plant_cs` (``method`` is then not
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
    from cosim_formation.fmu.plant import fmu_start_values

    mapping = mapping or PlantMap()
    md = load_description(path)
    if md.modelExchange is None:
        from cosim_formation.fmu.linearize_cs import linearize_plant_cs

        return on_interface(linearize_plant_cs(path, start=start, mapping=mapping), mapping)
    names = {v.name for v in md.modelVariables}
    hover = {mapping.fmu_name(n): mapping.entry(n).to_fmu(0.0) for n in (*INPUTS, *WIND)
             if n not in mapping.absent and mapping.fmu_name(n) in names}
    lin = linearize_fmu(path, inputs=[mapping.fmu_name(n) for n in INPUTS],
                        outputs=[mapping.fmu_name(n) for n in OUTPUTS],
                        start={**hover, **fmu_start_values(start, mapping)}, method=method)
    return on_interface(lin, mapping)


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
            slave.set_states(0.0, x)
            sides.append(evaluate())
        columns.append((sides[0] - sides[1]) / (2 * h))
    slave.set_states(0.0, x0)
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
