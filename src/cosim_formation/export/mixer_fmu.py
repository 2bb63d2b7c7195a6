"""The PWM motor mixer (paper eq. 22) as an FMI 2.0 or 3.0 Co-Simulation FMU.

A hand-written C model core (``c/mixer_core.c``) behind the discrete blocks' FMI
interfaces (:mod:`cosim_formation.export.block_fmu`): the sums in the order of
:meth:`cosim_formation.blocks.mixer.MotorMixer.output`, so that the FMU gives the block's
outputs bit for bit. Nothing is fixed by the build: one FMU serves every vehicle.

Variables: parameters ``mass`` (kg) and ``g`` (m/s2), both > 0 (checked when
initialization ends); inputs ``U[1]`` .. ``U[4]``; outputs ``pwm[1]`` .. ``pwm[4]``, which
depend directly on the four inputs (direct feedthrough, no state).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from cosim_formation.blocks.units import INPUT_UNITS
from cosim_formation.errors import ExportError
from cosim_formation.export.block_fmu import BlockSpec, Variable, build_block_fmu, with_starts

#: The model core's C file.
CORE_FILES = ("mixer_core.c",)
#: Defaults of the parameters: the paper's follower mass and gravity.
DEFAULT_MASS = 0.64
DEFAULT_G = 9.81


def mixer_spec() -> BlockSpec:
    """The mixer FMU's variables, core and dependencies."""
    variables = [
        Variable("mass", "Real", 0, "parameter", DEFAULT_MASS, "kg", "vehicle mass, > 0"),
        Variable("g", "Real", 1, "parameter", DEFAULT_G, "m/s2", "gravity, > 0"),
    ]
    for e, unit in enumerate(INPUT_UNITS):
        name = "u1 (thrust beyond hover)" if e == 0 else f"u{e + 1} (moment input)"
        variables.append(Variable(f"U[{e + 1}]", "Real", 2 + e, "input", 0.0,
                                  unit, name))
    for e in range(4):
        variables.append(Variable(f"pwm[{e + 1}]", "Real", 6 + e, "output", None, None,
                                  f"PWM_M{e + 1} of eq. (22)"))
    inputs = tuple(f"U[{e + 1}]" for e in range(4))
    return BlockSpec(
        identifier="MotorMixer",
        description="PWM motor mixer of eq. (22): PWM values of the four motors from U",
        variables=tuple(variables), core_files=CORE_FILES, feedthrough=True,
        dependencies={f"pwm[{e + 1}]": inputs for e in range(4)})


def mixer_parameters(vehicle: Any, *, g: float) -> dict[str, float]:
    """The parameter values that make the mixer FMU the mixer of ``vehicle``.

    Parameters
    ----------
    vehicle : object with a ``mass`` attribute, mapping with a ``"mass"`` key, or float
        A scenario vehicle (its ``mass``, kg), its table as read from TOML, or the mass.
    g : float
        Gravity, m/s^2 (the scenario's ``design.g``).

    Returns
    -------
    dict of str to float
        ``{"mass": ..., "g": ...}``.

    Raises
    ------
    ExportError
        A mass or g that is not a finite number > 0, naming the key.

    """
    mass: Any = vehicle.get("mass") if isinstance(vehicle, Mapping) else getattr(
        vehicle, "mass", vehicle)
    values = {}
    pairs: tuple[tuple[str, Any], ...] = (("mass", mass), ("g", g))
    for key, value in pairs:
        try:
            number = float(value)
        except (TypeError, ValueError) as error:
            raise ExportError(f"mixer FMU: {key} must be a number, got {value!r}") from error
        if not (number > 0.0 and number < float("inf")):
            raise ExportError(f"mixer FMU: {key} must be > 0 and finite, got {value!r}")
        values[key] = number
    return values


def build_mixer_fmu(target: Path | str, *, fmi_version: int = 2,
                    start: Mapping[str, float] | None = None,
                    identifier: str = "MotorMixer") -> Path:
    """Build the motor mixer's FMU into ``target`` (a ``.fmu`` file).

    Parameters
    ----------
    target : Path or str
        The FMU to write; replaced only once the new one is whole and valid.
    fmi_version : {2, 3}
        FMI 2.0 or 3.0 Co-Simulation.
    start : mapping of str to float, optional
        Start values of parameters or inputs (e.g. :func:`mixer_parameters`).
    identifier : str
        Model identifier (the name of the binary).

    Returns
    -------
    Path
        ``target``.

    Raises
    ------
    ExportError
        A bad ``fmi_version``, an unknown name in ``start``, a compiler failure or an
        invalid FMU.

    """
    spec = with_starts(mixer_spec(), start, what="mixer FMU")
    if identifier != spec.identifier:
        spec = replace(spec, identifier=identifier)
    return build_block_fmu(spec, Path(target), fmi_version=fmi_version)
