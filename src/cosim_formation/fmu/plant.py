"""The plant interface of the project's quadcopter plants (docs/export.md) and its check.

A plant FMU offers the inputs ``u1`` (N), ``u2``, ``u3``, ``u4`` and optionally ``wind_x``,
``wind_y``, ``wind_z`` (m/s); the outputs ``x, vx, y, vy, z, vz, psi, dpsi, theta, dtheta,
phi, dphi`` (positions m, velocities m/s, angles rad, rates rad/s); the parameters ``m``,
``g``, ``x0``, ``y0``, ``z0``. :func:`check_plant_interface` refuses an FMU that lacks a
name, has it with another causality, or declares another unit, listing every problem and
what the FMU offers.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from fmpy.model_description import ModelDescription

from cosim_formation.errors import PlantInterfaceError
from cosim_formation.fmu.block import FMUBlock
from cosim_formation.fmu.description import (
    REAL_TYPES,
    load_description,
    variable_unit,
    variables_by_name,
)

#: required inputs and their units (None: any unit)
INPUTS: dict[str, str | None] = {"u1": "N", "u2": None, "u3": None, "u4": None}
#: optional inputs and their units
WIND: dict[str, str] = {"wind_x": "m/s", "wind_y": "m/s", "wind_z": "m/s"}
#: required outputs in the paper's state order, and their units
OUTPUTS: dict[str, str] = {
    "x": "m", "vx": "m/s", "y": "m", "vy": "m/s", "z": "m", "vz": "m/s",
    "psi": "rad", "dpsi": "rad/s", "theta": "rad", "dtheta": "rad/s",
    "phi": "rad", "dphi": "rad/s",
}
#: required parameters
PARAMETERS: tuple[str, ...] = ("m", "g", "x0", "y0", "z0")


def check_plant_interface(md: ModelDescription, *, where: str) -> bool:
    """Check the plant interface; return whether the FMU has all three wind inputs.

    Parameters
    ----------
    md : ModelDescription
        The FMU's model description.
    where : str
        Name used in the message (block or file).

    Raises
    ------
    PlantInterfaceError
        Listing every missing or wrong name, and what the FMU offers.

    """
    variables = variables_by_name(md)
    problems: list[str] = []

    def need(name: str, causality: str, unit: str | None) -> bool:
        var = variables.get(name)
        if var is None:
            problems.append(f"missing {causality} {name!r}")
            return False
        if var.causality != causality:
            problems.append(f"{name!r} is a {var.causality}, expected {causality}")
        elif var.type not in REAL_TYPES:
            problems.append(f"{name!r} is {var.type}, expected a real")
        elif unit is not None and variable_unit(var) != unit:
            problems.append(f"{name!r} has unit {variable_unit(var)!r}, expected {unit!r}")
        return True

    for name, unit in INPUTS.items():
        need(name, "input", unit)
    for name, unit in OUTPUTS.items():
        need(name, "output", unit)
    for name in PARAMETERS:
        need(name, "parameter", None)
    winds = [name for name in WIND if name in variables]
    for name in winds:
        need(name, "input", WIND[name])
    if problems:
        def offered(causality: str) -> list[str]:
            return [v.name for v in md.modelVariables if v.causality == causality]

        raise PlantInterfaceError(
            f"{where}: {md.modelName} does not offer the plant interface: "
            f"{'; '.join(problems)}. It offers inputs {offered('input')}, outputs "
            f"{offered('output')}, parameters {offered('parameter')}"
        )
    return len(winds) == len(WIND)


class PlantBlock(FMUBlock):
    """A plant FMU, checked against the plant interface on load.

    Parameters
    ----------
    name : str
        Block name.
    path : path-like
        The plant ``.fmu``.
    vector : bool
        True: ports ``U`` (4,) [u1..u4] and ``X`` (12,) in the paper's state order (and
        ``wind`` (3,) when ``wind``); False: one scalar port per variable, named as in the FMU.
    wind : bool
        Expose the wind inputs as ports (else they keep their start values).
    start : mapping, optional
        Start values, e.g. ``{"m": 0.64, "x0": 1.0}``.
    tolerance : float, optional
        Integration tolerance of the FMU.
    period : int
        Steps between runs (1: every base step).

    """

    def __init__(
        self,
        name: str,
        path: str | os.PathLike[str],
        *,
        vector: bool = False,
        wind: bool = False,
        start: Mapping[str, Any] | None = None,
        tolerance: float | None = None,
        period: int = 1,
    ) -> None:
        has_wind = check_plant_interface(load_description(path), where=f"block {name!r}")
        if wind and not has_wind:
            raise PlantInterfaceError(
                f"block {name!r}: wind inputs requested but the FMU lacks some of {list(WIND)}"
            )
        in_names = list(INPUTS) + (list(WIND) if wind else [])
        if vector:
            inputs: Any = {"U": list(INPUTS)} | ({"wind": list(WIND)} if wind else {})
            outputs: Any = {"X": list(OUTPUTS)}
        else:
            inputs, outputs = in_names, list(OUTPUTS)
        super().__init__(name, path, inputs=inputs, outputs=outputs, start=start,
                         tolerance=tolerance, period=period)
