"""The paper's design data (its Appendix and Section II), as named constants.

All arrays are read-only. Units are SI: masses in kg, g in m/s^2, poles in rad/s.
The state order is the paper's ``[x vx y vy z vz psi dpsi theta dtheta phi dphi]``
and the input order ``[u1 u2 u3 u4]`` (thrust minus hover thrust in N, then the yaw,
pitch and roll angular accelerations in rad/s^2).
"""

from __future__ import annotations

import numpy as np


def _frozen(values: object, *, dtype: type = float) -> np.ndarray:
    array: np.ndarray = np.array(values, dtype=dtype)
    array.setflags(write=False)
    return array


#: Mass of the leader, kg (Section II.A).
PAPER_LEADER_MASS = 2.0
#: Mass of each follower, kg (Section II.A).
PAPER_FOLLOWER_MASS = 0.64
#: Gravitational acceleration, m/s^2.
PAPER_G = 9.81

#: Desired closed-loop poles of the leader, rad/s, shape (12,) complex (Appendix).
#: Two conjugate pairs appear twice; their multiplicity (2) is below rank(B) = 4.
PAPER_LEADER_POLES = _frozen(
    [
        -1.9054 + 1.6368j, -1.9054 - 1.6368j,
        -0.2350 + 0.0835j, -0.2350 - 0.0835j,
        -0.1737 + 0.0720j, -0.1737 - 0.0720j,
        -1.9054 + 1.6368j, -1.9054 - 1.6368j,
        -0.2350 + 0.0835j, -0.2350 - 0.0835j,
        -3.1214 + 0.0000j, -0.5065 + 0.0000j,
    ],
    dtype=complex,
)

#: The same twelve poles chain by chain for the per-axis placement
#: (:mod:`cosim_formation.control.axis_placement`), shape (12,) complex: x-theta and
#: y-phi each get one copy of the two repeated pairs (the vehicle is symmetric in x and y,
#: and the Appendix repeats exactly those two pairs), z the two real poles and psi the
#: remaining pair. Of the two ways to give z and psi the rest, this one agrees with the
#: Appendix gain's own closed loop, whose mode near -0.5 lies 75 % in z and whose pair
#: near -0.17 +- 0.07j lies more in psi (52 %) than in z (35 %) (``bench/leader_design.py``
#: prints these shares).
PAPER_LEADER_AXIS_POLES = _frozen(
    [
        -1.9054 + 1.6368j, -1.9054 - 1.6368j, -0.2350 + 0.0835j, -0.2350 - 0.0835j,
        -1.9054 + 1.6368j, -1.9054 - 1.6368j, -0.2350 + 0.0835j, -0.2350 - 0.0835j,
        -3.1214 + 0.0000j, -0.5065 + 0.0000j,
        -0.1737 + 0.0720j, -0.1737 - 0.0720j,
    ],
    dtype=complex,
)

#: The leader's pole-placement gain matrix as printed in the Appendix (4 decimals),
#: shape (4, 12).
PAPER_LEADER_GAIN = _frozen(
    [
        [0.0557, 0.1602, 0.1641, 0.4351, 0.5483, 2.5271,
         0.3093, 1.9635, 0.6765, -0.2422, -0.2322, 0.1653],
        [-0.0172, 0.4065, 0.1405, 0.3571, 0.3443, 1.1077,
         0.4117, 2.4180, -1.3149, -0.4698, -0.2773, 0.1314],
        [-0.0381, -0.3742, -0.0096, -0.0279, -0.0248, -0.0458,
         -0.0387, -0.1789, 8.4567, 4.4017, -0.1616, -0.1089],
        [0.0008, 0.0591, 0.0559, 0.3689, 0.0445, 0.1450,
         0.0472, 0.2508, -0.3756, -0.1682, 8.4043, 4.4536],
    ]
)

#: Diagonal of the LQR-PI state weight, shape (27,): 3 entries for the integrated
#: tracking error e_y, 12 for the follower state X_F, 12 for the leader state X_L.
PAPER_Q_DIAGONAL = _frozen(
    [4000, 4000, 5000,
     4000, 1, 4000, 1, 5000, 20, 0.25, 1, 1000, 50, 1000, 50,
     4000, 1, 4000, 1, 5000, 20, 0.25, 1, 1000, 50, 1000, 50]
)
#: LQR-PI state weight, shape (27, 27).
PAPER_Q = _frozen(np.diag(PAPER_Q_DIAGONAL))
#: LQR-PI input weight, shape (4, 4).
PAPER_R = _frozen(np.diag([100.0, 0.1, 25.0, 25.0]))

#: The closed loop's peak singular value reported in Section III.A, dB.
PAPER_HINF_DB = -18.4
#: The H-infinity norm reported with it (absolute).
PAPER_HINF_NORM = 0.12
