"""The plant equations written again, independently of the Modelica sources, for references.

State order (the paper's): x, vx, y, vy, z, vz, psi, dpsi, theta, dtheta, phi, dphi.
Input order: u1, u2, u3, u4, wind_x, wind_y, wind_z.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

STATES = ("x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta", "phi", "dphi")
INPUTS = ("u1", "u2", "u3", "u4", "wind_x", "wind_y", "wind_z")


def nonlinear_rhs(s, u, *, m, g, c_drag=0.0):
    """Paper eq. (1) in state form with u1 = u - m g, plus linear drag against the wind."""
    _, vx, _, vy, _, vz, _, dpsi, theta, dtheta, phi, dphi = s
    a = u[0] / m + g
    k = c_drag / m
    return np.array([
        vx, -a * np.sin(theta) + k * (u[4] - vx),
        vy, a * np.cos(theta) * np.sin(phi) + k * (u[5] - vy),
        vz, a * np.cos(theta) * np.cos(phi) - g + k * (u[6] - vz),
        dpsi, u[1], dtheta, u[2], dphi, u[3],
    ])


def linear_rhs(s, u, *, m, g, c_drag=0.0):
    """Paper eq. (2): the hover linearisation, plus linear drag against the wind."""
    _, vx, _, vy, _, vz, _, dpsi, theta, dtheta, phi, dphi = s
    k = c_drag / m
    return np.array([
        vx, -g * theta + k * (u[4] - vx),
        vy, g * phi + k * (u[5] - vy),
        vz, u[0] / m + k * (u[6] - vz),
        dpsi, u[1], dtheta, u[2], dphi, u[3],
    ])


RHS = {"Nonlinear": nonlinear_rhs, "LinearHover": linear_rhs}


def zoh_reference(rhs, s0, times, inputs, **params):
    """Solve with DOP853 (rtol = atol = 1e-12), inputs held over each interval.

    Parameters
    ----------
    rhs : callable
        ``rhs(s, u, **params)``.
    s0 : array (12,)
        Initial state.
    times : array (n,)
        Communication points.
    inputs : array (n, 7)
        Input at each communication point, held until the next one.

    Returns
    -------
    array (n, 12)
        The state at each communication point.
    """
    out = np.empty((len(times), len(s0)))
    out[0] = s = np.asarray(s0, dtype=float)
    for k in range(len(times) - 1):
        uk = inputs[k]
        sol = solve_ivp(lambda _t, st, uk=uk: rhs(st, uk, **params), (times[k], times[k + 1]),
                        s, method="DOP853", rtol=1e-12, atol=1e-12)
        out[k + 1] = s = sol.y[:, -1]
    return out
