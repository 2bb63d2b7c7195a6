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

from collections.abc import Callable

import numpy as np

from cosim_formation.blocks.units import INPUT_UNITS
from cosim_formation.master.block import DIMENSIONLESS, Block, Gather, Port, stack_views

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

    #: mixers share a bank (:mod:`cosim_formation.master.banks`)
    bank_key = "MotorMixer"

    def on_bind(self) -> None:
        """Cache the views."""
        self._U, self._pwm = self.u["U"], self.y["pwm"]

    def output(self, t: float) -> None:
        """Write the PWM values (sums in the order of :func:`_mix_rows`).

        The terms of MIX that are 0 are left out: they change at most the sign of a zero
        sum, which adding the hover thrust (m g > 0) removes.
        """
        u0, u1, u2, u3 = self._U.tolist()
        h = self.hover
        self._pwm[:] = (((u0 + u2) + u1) + h, (u0 + (-u1 - u3)) + h, ((u0 - u2) + u1) + h,
                        (u0 + (u3 - u1)) + h)

    @classmethod
    def make_bank(cls, members: list[MotorMixer]) -> Callable[[float], None] | None:
        """All members' :meth:`output` as array operations (None: ports not laid out)."""
        pwm = stack_views([m._pwm for m in members])
        if pwm is None:
            return None
        gather = Gather([m._U for m in members])
        offset = np.array([m._offset for m in members])
        first, second = np.empty(pwm.shape), np.empty(pwm.shape)

        def output(t: float) -> None:
            _mix_rows(gather(), offset, pwm, first, second)

        return output


def _mix_rows(U: np.ndarray, offset: np.ndarray, out: np.ndarray, first: np.ndarray,
              second: np.ndarray) -> None:
    """``out = (MIX[:, 0] u0 + MIX[:, 2] u2) + (MIX[:, 1] u1 + MIX[:, 3] u3) + offset``.

    The one order of the sums of eq. (22) for one vehicle and for many (U, out, offset and
    the work arrays first, second: shape (n, 4)), so that both give the same bits.
    """
    np.multiply(U[:, 0:1], MIX[:, 0], out=first)
    np.multiply(U[:, 2:3], MIX[:, 2], out=second)
    np.add(first, second, out=first)
    np.multiply(U[:, 1:2], MIX[:, 1], out=second)
    np.add(second, np.multiply(U[:, 3:4], MIX[:, 3]), out=second)
    np.add(first, second, out=first)
    np.add(first, offset, out=out)
