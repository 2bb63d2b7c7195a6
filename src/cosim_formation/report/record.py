"""The recorded signals of a formation flight, by vehicle and signal name."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FlightRecord:
    """Time series of a run, named ``vehicle.signal`` (e.g. ``leader.x``, ``follower1.u1``).

    Attributes
    ----------
    time : ndarray, shape (n,)
        Communication points, s.
    roles : dict of str to str
        Vehicle name -> ``"leader"`` or ``"follower"``, in the scenario's order.
    signals : dict of str to ndarray
        ``"vehicle.signal"`` -> values, shape (n,), in SI units (see the scenario schema).

    """

    time: np.ndarray
    roles: dict[str, str]
    signals: dict[str, np.ndarray]

    @property
    def vehicles(self) -> tuple[str, ...]:
        """Vehicle names in order."""
        return tuple(self.roles)

    @property
    def leader(self) -> str:
        """Name of the leader."""
        return next(v for v, role in self.roles.items() if role == "leader")

    @property
    def followers(self) -> tuple[str, ...]:
        """Names of the followers in order."""
        return tuple(v for v, role in self.roles.items() if role == "follower")

    def __len__(self) -> int:
        return int(self.time.shape[0])

    def get(self, vehicle: str, signal: str) -> np.ndarray:
        """One signal, shape (n,)."""
        return self.signals[f"{vehicle}.{signal}"]

    def stack(self, vehicle: str, names: tuple[str, ...]) -> np.ndarray:
        """Several signals of one vehicle side by side, shape (n, len(names))."""
        return np.column_stack([self.get(vehicle, n) for n in names]) if len(self) else \
            np.empty((0, len(names)))

    def positions(self, vehicle: str) -> np.ndarray:
        """Measured position x, y, z (plant + output disturbance), shape (n, 3), m."""
        return self.stack(vehicle, ("x", "y", "z"))

    def true_positions(self, vehicle: str) -> np.ndarray:
        """Where the vehicle really is: the plant's x, y, z, shape (n, 3), m."""
        return self.stack(vehicle, ("plant_x", "plant_y", "plant_z"))

    def separations(self, follower: str) -> np.ndarray:
        """Desired separation of a follower from the leader, shape (n, 3), m."""
        return self.stack(follower, ("d_x", "d_y", "d_z"))
