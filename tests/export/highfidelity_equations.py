"""Plants.HighFidelity written again for references, in another form than the Modelica source.

The attitude is a rotation matrix R (body to earth) integrated as dR = R [w]x, not Euler
angles; the allocation solves the 4x4 system of the rotor geometry numerically instead of
the model's closed form; the Euler angles and their rates are read off R at the end. The
angle convention is the model's: R = Rz(psi) Rx(-phi) Ry(-theta).

State (22): position (3), velocity (3), R (9, row-major), body rates (3), rotor speeds (4).
Inputs (7): u1, u2, u3, u4, wind_x, wind_y, wind_z.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

PARAMS = {"m": 0.64, "g": 9.81, "l": 0.23, "Ixx": 7.5e-3, "Iyy": 7.5e-3, "Izz": 1.3e-2,
          "Jr": 6e-5, "kf": 3.13e-5, "km": 7.5e-7, "tau_m": 0.02, "c_drag": 0.1}
#: rotor positions in the body frame (x forward, y left), in units of the arm length
ROTOR_XY = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
#: spin of each rotor about the body z axis (+1 counter-clockwise seen from above)
SPIN = np.array([-1.0, 1.0, -1.0, 1.0])
OUTPUTS = ("x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta", "phi", "dphi")


def hover_speed(p):
    return np.sqrt(p["m"] * p["g"] / (4 * p["kf"]))


def wrench_matrix(p):
    """[thrust, tau_x, tau_y, tau_z] = M @ w^2 for the rotor geometry."""
    x, y = p["l"] * ROTOR_XY[:, 0], p["l"] * ROTOR_XY[:, 1]
    return np.vstack([np.full(4, p["kf"]), p["kf"] * y, -p["kf"] * x, -SPIN * p["km"]])


def hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rhs(s, u, p):
    v, R, w, rotor = s[3:6], s[6:15].reshape(3, 3), s[15:18], s[18:22]
    inertia = np.diag([p["Ixx"], p["Iyy"], p["Izz"]])
    # desired thrust and torques: the paper's angles are minus the body roll and pitch
    wrench = np.array([u[0] + p["m"] * p["g"], -p["Ixx"] * u[3], -p["Iyy"] * u[2],
                       p["Izz"] * u[1]])
    command = np.sqrt(np.maximum(np.linalg.solve(wrench_matrix(p), wrench), 0.0))
    rotor_dot = (command - rotor) / p["tau_m"]
    force_torque = wrench_matrix(p) @ rotor**2
    e3 = np.array([0.0, 0.0, 1.0])
    accel = (R @ e3 * force_torque[0] - p["m"] * p["g"] * e3
             + p["c_drag"] * (u[4:7] - v)) / p["m"]
    h_rotors = p["Jr"] * (SPIN @ rotor) * e3
    w_dot = np.linalg.solve(inertia, force_torque[1:] - np.cross(w, inertia @ w + h_rotors)
                            - p["Jr"] * (SPIN @ rotor_dot) * e3)
    return np.concatenate([v, accel, (R @ hat(w)).ravel(), w_dot, rotor_dot])


def initial_state(p, *, position=(0.0, 0.0, 0.0)):
    s = np.zeros(22)
    s[0:3] = position
    s[6:15] = np.eye(3).ravel()
    s[18:22] = hover_speed(p)
    return s


def outputs(s):
    """The twelve interface outputs (paper's order) of a reference state."""
    R, w = s[6:15].reshape(3, 3), s[15:18]
    dR = R @ hat(w)
    a = np.arcsin(R[2, 1])                      # R = Rz(psi) Rx(a) Ry(b), a = -phi, b = -theta
    b = np.arctan2(-R[2, 0], R[2, 2])
    psi = np.arctan2(-R[0, 1], R[1, 1])
    da = dR[2, 1] / np.cos(a)
    db = (-dR[2, 0] * R[2, 2] + R[2, 0] * dR[2, 2]) / (R[2, 0] ** 2 + R[2, 2] ** 2)
    dpsi = (-dR[0, 1] * R[1, 1] + R[0, 1] * dR[1, 1]) / (R[0, 1] ** 2 + R[1, 1] ** 2)
    return np.array([s[0], s[3], s[1], s[4], s[2], s[5], psi, dpsi, -b, -db, -a, -da])


def zoh_reference(s0, times, inputs, p):
    """DOP853 (rtol = atol = 1e-12), inputs held over each interval.

    Returns
    -------
    outputs : array (n, 12)
        Interface outputs at each of the n communication points.
    rotors : array (n, 4)
        Rotor speeds, rad/s.
    """
    out, rotors = np.empty((len(times), 12)), np.empty((len(times), 4))
    s = np.asarray(s0, dtype=float)
    out[0], rotors[0] = outputs(s), s[18:22]
    for k in range(len(times) - 1):
        uk = inputs[k]
        sol = solve_ivp(lambda _t, st, uk=uk: rhs(st, uk, p), (times[k], times[k + 1]), s,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        s = sol.y[:, -1]
        out[k + 1], rotors[k + 1] = outputs(s), s[18:22]
    return out, rotors
