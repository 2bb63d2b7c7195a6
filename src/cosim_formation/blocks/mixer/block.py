"""The motor mixer of paper eq. (22): PWM values of the four motors from U.

With the total thrust u = u1 + m*g (N) and the moment inputs tau_psi = u2,
tau_theta = u3, tau_phi = u4 (rad/s^2)::

    PWM_M1 = u + tau_theta + tau_psi
    PWM_M2 = u - tau_phi   - tau_psi
    PWM_M3 = u - tau_theta + tau_psi
    PWM_M4 = u + tau_phi   - tau_psi

The paper adds these numbers as they are (its reference [18] scales them to a motor's
PWM range); here they are the sums of the SI values, dimensionless. :func:`pwm` is the one
Python form of the sums, in one order, for numbers and for arrays alike; the C core
(``mixer_core.c``) sums in the same order, so both give the same bits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from cosim_formation.blocks.units import INPUT_UNITS
from cosim_formation.errors import BlockParameterError
from cosim_formation.master.block import DIMENSIONLESS, Block, Port
from cosim_formation.master.forms import CoreForm
from cosim_formation.native.core import CoreSpec, Variable

#: the core's C file, beside this module
CORE = Path(__file__).with_name("mixer_core.c")
#: the core's parameters' defaults: the paper's follower mass (kg) and gravity (m/s^2)
DEFAULT_MASS = 0.64
DEFAULT_G = 9.81

X = TypeVar("X", float, np.ndarray)


def pwm(u1: X, u2: X, u3: X, u4: X, hover: float) -> tuple[X, X, X, X]:
    """Eq. (22), the sums in the order of the C core, for numbers or arrays.

    The terms of the equations that are 0 are left out: they change at most the sign of a
    zero sum, which adding the hover thrust (m g > 0) removes.

    Parameters
    ----------
    u1, u2, u3, u4 : float or ndarray
        Thrust beyond hover (N) and the moment inputs (rad/s^2), all of one shape.
    hover : float
        The hover thrust m g, N.

    Returns
    -------
    tuple of 4
        PWM_M1 .. PWM_M4, each of the inputs' shape.

    """
    return (((u1 + u3) + u2) + hover, (u1 + (-u2 - u4)) + hover, ((u1 - u3) + u2) + hover,
            (u1 + (u4 - u2)) + hover)


def mix(U: np.ndarray, *, mass: float, g: float) -> np.ndarray:
    """Eq. (22) for an array of inputs.

    Parameters
    ----------
    U : ndarray, shape (..., 4)
        Control inputs u1 (N), u2, u3, u4 (rad/s^2).
    mass, g : float
        Vehicle mass (kg) and gravity (m/s^2): u = u1 + mass*g.

    Returns
    -------
    ndarray, shape (..., 4)
        PWM_M1 .. PWM_M4.

    """
    U = np.asarray(U, dtype=float)
    return np.stack(pwm(U[..., 0], U[..., 1], U[..., 2], U[..., 3], float(mass) * float(g)),
                    axis=-1)


def mixer_spec() -> CoreSpec:
    """The mixer core's variables: ``mass``, ``g``; inputs ``U[1..4]``; outputs ``pwm[1..4]``."""
    variables = [
        Variable("mass", "Real", 0, "parameter", DEFAULT_MASS, "kg", "vehicle mass, > 0"),
        Variable("g", "Real", 1, "parameter", DEFAULT_G, "m/s2", "gravity, > 0"),
    ]
    for e, unit in enumerate(INPUT_UNITS):
        name = "u1 (thrust beyond hover)" if e == 0 else f"u{e + 1} (moment input)"
        variables.append(Variable(f"U[{e + 1}]", "Real", 2 + e, "input", 0.0, unit, name))
    for e in range(4):
        variables.append(Variable(f"pwm[{e + 1}]", "Real", 6 + e, "output", None, None,
                                  f"PWM_M{e + 1} of eq. (22)"))
    inputs = tuple(f"U[{e + 1}]" for e in range(4))
    return CoreSpec(
        identifier="MotorMixer",
        description="PWM motor mixer of eq. (22): PWM values of the four motors from U",
        variables=tuple(variables), core=CORE, feedthrough=True,
        dependencies={f"pwm[{e + 1}]": inputs for e in range(4)})


def mixer_parameters(vehicle: Any, *, g: float) -> dict[str, float]:
    """The parameter values that make the mixer core the mixer of ``vehicle``.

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
    BlockParameterError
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
            raise BlockParameterError(f"motor mixer: {key} must be a number, got "
                                      f"{value!r}") from error
        if not (number > 0.0 and math.isfinite(number)):
            raise BlockParameterError(f"motor mixer: {key} must be > 0 and finite, got "
                                      f"{value!r}")
        values[key] = number
    return values


class MotorMixer(Block):
    """Input ``U`` (4,); output ``pwm`` (4,), eq. (22). Direct feedthrough, no state.

    Parameters
    ----------
    name : str
        Block name.
    mass, g : float
        Vehicle mass (kg) and gravity (m/s^2), both > 0.

    Raises
    ------
    BlockParameterError
        A mass or g that is not a finite number > 0.

    """

    def __init__(self, name: str, *, mass: float, g: float) -> None:
        super().__init__(name, inputs=[Port("U", (4,), INPUT_UNITS)],
                         outputs=[Port("pwm", (4,), (DIMENSIONLESS,) * 4)], feedthrough=["U"])
        self.values = mixer_parameters(mass, g=g)
        self.hover = self.values["mass"] * self.values["g"]

    def on_bind(self) -> None:
        """Cache the views."""
        self._U, self._pwm = self.u["U"], self.y["pwm"]

    def output(self, t: float) -> None:
        """Write the PWM values (:func:`pwm`)."""
        u1, u2, u3, u4 = self._U.tolist()
        self._pwm[:] = pwm(u1, u2, u3, u4, self.hover)

    def core_form(self, *, step: float) -> CoreForm:
        """The mixer core with this vehicle's mass and gravity (no state, no time)."""
        return CoreForm(mixer_spec(), self.values, update=False)
