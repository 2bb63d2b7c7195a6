"""The quadcopter's linear model about hover (paper eq. 2).

State ``[x vx y vy z vz psi dpsi theta dtheta phi dphi]`` (m, m/s, rad, rad/s), input
``U = [u1 u2 u3 u4]`` (u1 thrust minus hover thrust m*g in N; u2, u3, u4 the yaw, pitch
and roll angular accelerations in rad/s^2), performance output ``[x y z]`` (m):

    dx = vx, dvx = -g*theta, dy = vy, dvy = g*phi, dz = vz, dvz = u1/m,
    dpsi = u2, dtheta = u3, dphi = u4 (and each angle's rate integrates to the angle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim_formation.control import _checks
from cosim_formation.errors import ControlDesignError

#: State names in the paper's order.
STATE_NAMES: tuple[str, ...] = (
    "x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta", "phi", "dphi")
#: Input names.
INPUT_NAMES: tuple[str, ...] = ("u1", "u2", "u3", "u4")
#: Performance output names.
OUTPUT_NAMES: tuple[str, ...] = ("x", "y", "z")
#: Performance output matrix: the rows of the identity that select x, y, z, shape (3, 12).
OUTPUT_MATRIX = np.eye(len(STATE_NAMES))[[STATE_NAMES.index(name) for name in OUTPUT_NAMES]]
OUTPUT_MATRIX.setflags(write=False)


@dataclass(frozen=True)
class LinearModel:
    """A linear time-invariant plant ``dX = A X + B U``, ``Y = C X``.

    Attributes
    ----------
    A : numpy.ndarray
        State matrix, shape (n, n).
    B : numpy.ndarray
        Input matrix, shape (n, m).
    C : numpy.ndarray
        Performance output matrix, shape (p, n).
    state_names, input_names, output_names : tuple of str
        Signal names, lengths n, m and p.

    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    state_names: tuple[str, ...] = STATE_NAMES
    input_names: tuple[str, ...] = INPUT_NAMES
    output_names: tuple[str, ...] = OUTPUT_NAMES

    def __post_init__(self) -> None:
        n, m, p = len(self.state_names), len(self.input_names), len(self.output_names)
        for name, shape in (("A", (n, n)), ("B", (n, m)), ("C", (p, n))):
            array = _checks.matrix(name, getattr(self, name), shape)  # a checked float copy
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return len(self.input_names)

    @property
    def n_outputs(self) -> int:
        """Number of performance outputs p."""
        return len(self.output_names)

    def output_embedding(self) -> np.ndarray:
        """Matrix E that puts an output vector into the state entries it measures.

        Returns
        -------
        numpy.ndarray
            Shape (n, p), ``E = C^T`` for a C that selects states; ``C E = I``.

        Raises
        ------
        ControlDesignError
            If C does not select p distinct states (rows of the identity).

        """
        selects = np.all((self.C == 0.0) | (self.C == 1.0)) and np.array_equal(
            self.C @ self.C.T, np.eye(self.n_outputs))
        if not selects:
            raise ControlDesignError(
                "C: expected rows of the identity (outputs that select states)")
        return self.C.T.copy()


def linear_model(*, mass: float, g: float = 9.81) -> LinearModel:
    """Build the hover linearisation of paper eq. (2).

    Parameters
    ----------
    mass : float
        Vehicle mass, kg; must be positive.
    g : float, optional
        Gravitational acceleration, m/s^2.

    Returns
    -------
    LinearModel
        A of shape (12, 12), B (12, 4), C (3, 12) selecting x, y, z.

    Raises
    ------
    ControlDesignError
        If the mass is not positive or g not finite.

    """
    if not (np.isfinite(mass) and mass > 0.0):
        raise ControlDesignError(f"mass: expected a positive value in kg, found {mass!r}")
    if not np.isfinite(g):
        raise ControlDesignError(f"g: expected a finite value in m/s^2, found {g!r}")
    index = {name: i for i, name in enumerate(STATE_NAMES)}
    A = np.zeros((12, 12))
    for position in range(0, 12, 2):
        A[position, position + 1] = 1.0
    A[index["vx"], index["theta"]] = -g
    A[index["vy"], index["phi"]] = g
    B = np.zeros((12, 4))
    B[index["vz"], 0] = 1.0 / mass
    B[index["dpsi"], 1] = 1.0
    B[index["dtheta"], 2] = 1.0
    B[index["dphi"], 3] = 1.0
    return LinearModel(A=A, B=B, C=OUTPUT_MATRIX)
