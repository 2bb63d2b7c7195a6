"""Names and SI units of the plant interface signals, as the FMUs declare them."""

from __future__ import annotations

from cosim_formation.control.models import INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES

#: Units of the twelve states ``x vx y vy z vz psi dpsi theta dtheta phi dphi``.
STATE_UNITS: tuple[str, ...] = (
    "m", "m/s", "m", "m/s", "m", "m/s", "rad", "rad/s", "rad", "rad/s", "rad", "rad/s")
#: Units of the control inputs ``u1 u2 u3 u4`` (thrust minus hover thrust, then the yaw,
#: pitch and roll angular accelerations).
INPUT_UNITS: tuple[str, ...] = ("N", "rad/s2", "rad/s2", "rad/s2")
#: Units of the performance outputs ``x y z``.
OUTPUT_UNITS: tuple[str, ...] = ("m", "m", "m")
#: Units of the command stream ``[r (m), dr/dt (m/s)]`` (delay compensation).
COMMAND_STREAM_UNITS: tuple[str, ...] = ("m", "m", "m", "m/s", "m/s", "m/s")
#: Index of x, y, z in the state vector.
POSITION_INDEX: tuple[int, ...] = tuple(STATE_NAMES.index(n) for n in OUTPUT_NAMES)

__all__ = [
    "COMMAND_STREAM_UNITS",
    "INPUT_NAMES",
    "INPUT_UNITS",
    "OUTPUT_NAMES",
    "OUTPUT_UNITS",
    "POSITION_INDEX",
    "STATE_NAMES",
    "STATE_UNITS",
]
