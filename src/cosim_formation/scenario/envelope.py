"""The flight envelope: a run stops as failed when a vehicle leaves its bounds.

Checked after the output phase of every step, on every vehicle (defaults in
:class:`~cosim_formation.scenario.schema.Envelope`, set in ``[simulation.envelope]``):

- ``position``: |x|, |y|, |z| (m) of the vehicle's state output;
- ``speed``: |vx|, |vy|, |vz| (m/s);
- ``attitude``: |psi|, |theta|, |phi| (rad);
- ``inputs``: |u1| (N), |u2|, |u3|, |u4| (rad/s^2) at the plant's input.

Every other signal of the diagram must stay finite. The check is the master's
:class:`~cosim_formation.master.observers.FiniteCheck` with bounds (one multiply and one
dot product per step); a vehicle outside its envelope ends the run like a block failure,
with the reason naming the vehicle, the signal, its value and the time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cosim_formation.master.observers import FiniteCheck
from cosim_formation.scenario.schema import Envelope

if TYPE_CHECKING:
    from cosim_formation.master.observers import Master

#: envelope key -> the signals it bounds and their unit
BOUNDED: dict[str, tuple[tuple[str, ...], str]] = {
    "position": (("x", "y", "z"), "m"),
    "speed": (("vx", "vy", "vz"), "m/s"),
    "attitude": (("psi", "theta", "phi"), "rad"),
    "inputs": (("u1", "u2", "u3", "u4"), "N or rad/s^2"),
}


class FlightEnvelope(FiniteCheck):
    """Bounds every vehicle's position, speed, attitude and inputs; the rest finite.

    Parameters
    ----------
    envelope : Envelope
        The bounds.
    signals : dict of str to (str, int or None)
        ``vehicle.signal`` -> (``block.port``, element index), as
        :attr:`~cosim_formation.scenario.builder.Flight.signals`.
    vehicles : sequence of str
        The vehicles to bound.
    fast : bool
        See :class:`~cosim_formation.master.observers.FiniteCheck`.

    """

    def __init__(self, envelope: Envelope, signals: dict[str, tuple[str, int | None]],
                 vehicles: list[str], *, fast: bool = True) -> None:
        super().__init__(fast=fast)
        self.envelope = envelope
        self.signals = signals
        self.vehicles = list(vehicles)
        self._named: dict[int, tuple[str, str, str]] = {}

    def weights(self, master: Master) -> np.ndarray:
        """The bound of each buffer entry (inf where only finiteness is checked)."""
        bounds = np.full(master.buffer.shape, np.inf)
        self._named = {}
        for vehicle in self.vehicles:
            for key, (names, unit) in BOUNDED.items():
                for name in names:
                    port, index = self.signals[f"{vehicle}.{name}"]
                    offset, _ = master.slots[port]
                    entry = offset + (index or 0)
                    bounds[entry] = getattr(self.envelope, key)
                    self._named[entry] = (f"{vehicle}.{name}", unit, key)
        return bounds

    def describe(self, index: int, value: float, t: float) -> str:
        """Name the vehicle, signal, value, time and the bound it broke."""
        if index not in self._named or not np.isfinite(value):
            return super().describe(index, value, t)
        name, unit, key = self._named[index]
        bound = getattr(self.envelope, key)
        return (f"{name} = {value:.6g} {unit} at t = {t:.10g} s is outside the flight "
                f"envelope (|{name.partition('.')[2]}| <= {bound:g} {unit}, "
                f"simulation.envelope.{key})")
