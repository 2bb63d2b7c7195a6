"""A plant FMU with its own names, units and sign conventions, mapped onto the plant interface.

Each interface variable (``u1..u4``, ``wind_x..z``, the twelve outputs, ``m, g, x0, y0,
z0``; see :mod:`cosim_formation.fmu.plant`) may be given an FMU variable ``name``, a ``gain``
and an ``offset``, SSP's linear transformation:

    interface value = gain * FMU value + offset

so an FMU output ``pitch`` in the aerospace convention is ``theta = -1 * pitch``, an
altitude in cm is ``z = 0.01 * alt_cm``; inputs and parameters are converted the other way
(FMU value = (interface value - offset) / gain). ``unit`` is the unit the FMU must declare
for that variable (by default the interface's own, as for an unmapped plant). ``absent``
lists the wind inputs the FMU does not have. A variable that is not mapped keeps its
interface name, gain 1, offset 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from cosim_formation.errors import PlantInterfaceError

#: required inputs and their units (None: any unit)
INPUTS: dict[str, str | None] = {"u1": "N", "u2": None, "u3": None, "u4": None}
#: optional inputs and their units
WIND: dict[str, str] = {"wind_x": "m/s", "wind_y": "m/s", "wind_z": "m/s"}
#: required outputs in the paper's state order, and their units
OUTPUTS: dict[str, str] = {
    "x": "m", "vx": "m/s", "y": "m", "vy": "m/s", "z": "m", "vz": "m/s",
    "psi": "rad", "dpsi": "rad/s", "theta": "rad", "dtheta": "rad/s",
    "phi": "rad", "dphi": "rad/s",
}
#: required parameters
PARAMETERS: tuple[str, ...] = ("m", "g", "x0", "y0", "z0")
#: every interface name
INTERFACE_NAMES: tuple[str, ...] = (*INPUTS, *WIND, *OUTPUTS, *PARAMETERS)
#: the wind inputs, which a mapping may declare absent
WIND_NAMES = tuple(WIND)


@dataclass(frozen=True)
class MapEntry:
    """One interface variable on the FMU: ``interface = gain * fmu + offset``."""

    name: str
    gain: float = 1.0
    offset: float = 0.0
    unit: str | None = None

    @property
    def identity(self) -> bool:
        """True when only the name differs."""
        return self.gain == 1.0 and self.offset == 0.0

    def to_fmu(self, value: float) -> float:
        """The FMU value for an interface value (inputs, parameters)."""
        return (value - self.offset) / self.gain


@dataclass(frozen=True)
class PlantMap:
    """Interface name -> :class:`MapEntry`, and the wind inputs the FMU lacks."""

    entries: Mapping[str, MapEntry] = field(default_factory=dict)
    absent: tuple[str, ...] = ()

    def entry(self, interface_name: str) -> MapEntry:
        """The entry of an interface variable (its own name, gain 1, when unmapped)."""
        return self.entries.get(interface_name, MapEntry(interface_name))

    def fmu_name(self, interface_name: str) -> str:
        """The FMU variable that carries an interface variable."""
        return self.entry(interface_name).name

    @property
    def identity(self) -> bool:
        """True when every entry only renames."""
        return all(e.identity for e in self.entries.values())

    @classmethod
    def from_table(cls, table: Mapping[str, Any], *, where: str,
                   known: tuple[str, ...] = INTERFACE_NAMES) -> PlantMap:
        """Read ``{"variables": {iface: {name, gain, offset, unit}}, "absent": [...]}``.

        Raises
        ------
        PlantInterfaceError
            An unknown key or interface name, a value of the wrong type, a zero or non-finite
            gain, a name used twice.

        """
        unknown = sorted(set(table) - {"variables", "absent"})
        if unknown:
            raise PlantInterfaceError(f"{where}: unknown keys {unknown} (allowed: "
                                      "'variables', 'absent')")
        variables, absent = table.get("variables", {}), table.get("absent", [])
        if not isinstance(variables, Mapping):
            raise PlantInterfaceError(f"{where}: variables: expected a table of interface "
                                      f"names, got {variables!r}")
        if not isinstance(absent, list | tuple) or not all(isinstance(a, str) for a in absent):
            raise PlantInterfaceError(f"{where}: absent: expected a list of wind input names "
                                      f"{list(WIND_NAMES)}, got {absent!r}")
        entries = {}
        for key, spec in variables.items():
            if key not in known:
                raise PlantInterfaceError(f"{where}: variables.{key}: not a plant interface "
                                          f"variable (known: {list(known)})")
            entries[key] = _entry(spec, where=f"{where}: variables.{key}")
        names = [e.name for e in entries.values()]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise PlantInterfaceError(f"{where}: FMU variables {twice} are mapped twice")
        wrong = [a for a in absent if a not in WIND_NAMES]
        if wrong:
            raise PlantInterfaceError(f"{where}: absent {wrong}: only the wind inputs "
                                      f"{list(WIND_NAMES)} may be absent")
        return cls(entries=entries, absent=tuple(absent))


def _entry(spec: Any, *, where: str) -> MapEntry:
    if isinstance(spec, str):
        return MapEntry(spec)
    if not isinstance(spec, Mapping):
        raise PlantInterfaceError(f"{where}: expected a name or a table with 'name', 'gain', "
                                  f"'offset', 'unit', got {spec!r}")
    extra = sorted(set(spec) - {"name", "gain", "offset", "unit"})
    if extra or not isinstance(spec.get("name"), str) or not spec["name"]:
        raise PlantInterfaceError(f"{where}: needs a 'name' (the FMU's variable) and only "
                                  f"'gain', 'offset', 'unit' besides (got {dict(spec)})")
    gain, offset = spec.get("gain", 1.0), spec.get("offset", 0.0)
    for label, value in (("gain", gain), ("offset", offset)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                value):
            raise PlantInterfaceError(f"{where}: {label} must be a finite number, got {value!r}")
    if gain == 0:
        raise PlantInterfaceError(f"{where}: gain must not be 0")
    unit = spec.get("unit")
    if unit is not None and not isinstance(unit, str):
        raise PlantInterfaceError(f"{where}: unit must be a string, got {unit!r}")
    return MapEntry(spec["name"], float(gain), float(offset), unit)
