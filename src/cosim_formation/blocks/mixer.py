"""The motor mixer of paper eq. (22): PWM values of the four motors from U.

With the total thrust u = u1 + m*g (N) and the moment inputs tau_psi = u2,
tau_theta = u3, tau_phi = u4 (rad/s^2)::

    PWM_M1 = u + tau_theta + tau_psi
    PWM_M2 = u - tau_phi   - tau_psi
    PWM_M3 = u - tau_theta + tau_psi
    PWM_M4 = u + tau_phi   - tau_psi

The paper adds these numbers as they are (its reference [18] scales them to a motor's
PWM range); here they are the sums of the SI values, dimensionless.
"""

from __future__ import annotations

import numpy as np

from cosim_formation.blocks.units import INPUT_UNITS
from cosim_formation.master.block import DIMENSIONLESS, Block, Port

#: PWM = MIX @ [u, tau_psi, tau_theta, tau_phi]
MIX = np.array([
    [1.0, 1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0, -1.0],
    [1.0, 1.0, -1.0, 0.0],
    [1.0, -1.0, 0.0, 1.0],
])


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
    total = np.array(U, dtype=float)
    total[..., 0] += mass * g
    return total @ MIX.T


class MotorMixer(Block):
    """Input ``U`` (4,); output ``pwm`` (4,), eq. (22). Direct feedthrough, no state.

    Parameters
    ----------
    name : str
        Block name.
    mass, g : float
        Vehicle mass (kg) and gravity (m/s^2).

    """

    def __init__(self, name: str, *, mass: float, g: float) -> None:
        super().__init__(name, inputs=[Port("U", (4,), INPUT_UNITS)],
                         outputs=[Port("pwm", (4,), (DIMENSIONLESS,) * 4)], feedthrough=["U"])
        self.hover = float(mass) * float(g)
        self._offset = MIX[:, 0] * self.hover

    def on_bind(self) -> None:
        """Cache the views."""
        self._U, self._pwm = self.u["U"], self.y["pwm"]

    def output(self, t: float) -> None:
        """Write the PWM values."""
        np.dot(MIX, self._U, out=self._pwm)
        self._pwm += self._offset
