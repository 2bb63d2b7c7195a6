"""The plant interface of the project's quadcopter plants (docs/export.md) and its check.

A plant FMU offers the inputs ``u1`` (N), ``u2``, ``u3``, ``u4`` and optionally ``wind_x``,
``wind_y``, ``wind_z`` (m/s); the outputs ``x, vx, y, vy, z, vz, psi, dpsi, theta, dtheta,
phi, dphi`` (positions m, velocities m/s, angles rad, rates rad/s); the parameters ``m``,
``g``, ``x0``, ``y0``, ``z0``. :func:`check_plant_interface` refuses an FMU that lacks a
name, has it with another causality, or declares another unit, listing every problem and
what the FMU offers. A :class:`~cosim_formation.fmu.plant_map.PlantMap` lets an FMU with
its own names, units and sign conventions offer the interface (:func:`plant_block`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from fmpy.model_description import ModelDescription

from cosim_formation.errors import PlantInterfaceError
from cosim_formation.fmu.block import FMUBlock
from cosim_formation.fmu.description import (
    REAL_TYPES,
    load_description,
    variable_unit,
    variables_by_name,
)
from cosim_formation.fmu.plant_map import INPUTS, OUTPUTS, PARAMETERS, WIND, PlantMap
from cosim_formation.master.block import Block, Port

__all__ = ["INPUTS", "OUTPUTS", "PARAMETERS", "WIND", "MappedPlantBlock", "PlantBlock",
           "check_plant_interface", "fmu_start_values", "plant_block"]

def check_plant_interface(md: ModelDescription, *, where: str,
                          mapping: PlantMap | None = None, source: str = "") -> bool:
    """Check the plant interface; return whether the FMU has all three wind inputs.

    Parameters
    ----------
    md : ModelDescription
        The FMU's model description.
    where : str
        Name used in the message (block or file).
    mapping : PlantMap, optional
        The FMU's own names, units and conventions (checked as strictly: each mapped
        variable must exist with the causality, a real type and the unit expected; an
        entry's ``unit`` declares the unit of a variable the FMU leaves without one,
        ``unit = ""`` the interface's own).
    source : str
        The FMU file, for the command in the message.

    Raises
    ------
    PlantInterfaceError
        Listing every missing or wrong name and what the FMU offers, then the plant-map
        options and the map entries that would make this FMU a plant
        (:func:`cosim_formation.fmu.map_skeleton.skeleton`).

    """
    mapping = mapping or PlantMap()
    variables = variables_by_name(md)
    problems: list[str] = []

    def need(name: str, causality: str, unit: str | None) -> None:
        entry = mapping.entry(name)
        fmu_name = entry.name
        label = repr(name) if fmu_name == name else f"{fmu_name!r} (mapped to {name!r})"
        want = entry.unit if entry.unit else unit
        var = variables.get(fmu_name)
        if var is None:
            problems.append(f"missing {causality} {label}")
        elif var.causality != causality:
            problems.append(f"{label} is a {var.causality}, expected {causality}")
        elif var.type not in REAL_TYPES:
            problems.append(f"{label} is {var.type}, expected a real")
        elif want is not None and _unit(variable_unit(var), entry.unit, unit) != want:
            have = variable_unit(var)
            problems.append(f"{label} has unit {have!r}, expected {want!r}" if have else
                            f"{label} declares no unit, expected {want!r}")

    for name, unit in INPUTS.items():
        need(name, "input", unit)
    for name, unit in OUTPUTS.items():
        need(name, "output", unit)
    for name in PARAMETERS:
        need(name, "parameter", None)
    winds = [name for name in WIND
             if name not in mapping.absent and mapping.fmu_name(name) in variables]
    for name in winds:
        need(name, "input", WIND[name])
    if problems:
        def offered(causality: str) -> list[str]:
            return [v.name for v in md.modelVariables if v.causality == causality]

        from cosim_formation.fmu.map_skeleton import skeleton

        command = f"cosim-formation fmu plant-map {source or 'FMU'} --out map.toml"
        raise PlantInterfaceError(
            f"{where}: {md.modelName} does not offer the plant interface: "
            f"{'; '.join(problems)}. It offers inputs {offered('input')}, outputs "
            f"{offered('output')}, parameters {offered('parameter')}.\n"
            "A plant map makes it one (its names; a 'unit' for a variable the FMU declares "
            "none for): --plant-map VEHICLE=map.toml (with --plant), or a plant_map table "
            "in the vehicle's [[vehicles]] (docs/fmus.md); "
            f"'{command}' writes this one, check the entries marked '#':\n"
            + skeleton(md, source=source, complete=False).rstrip()
        )
    return len(winds) == len(WIND)


def _unit(declared: str | None, mapped: str | None, interface: str | None) -> str | None:
    """The unit of an FMU variable: its own; when it has none, the map's declaration.

    ``unit = "..."`` in a map entry declares the unit of a variable the FMU leaves without
    one (``unit = ""``: the interface's own); a unit the FMU declares must match it.
    """
    if declared:
        return declared
    if mapped is None:
        return None
    return mapped or interface


def fmu_start_values(start: Mapping[str, Any] | None, mapping: PlantMap) -> dict[str, Any]:
    """Start values by interface name -> by FMU name, converted (other names kept)."""
    out = {}
    for name, value in (start or {}).items():
        entry = mapping.entry(name)
        out[entry.name] = entry.to_fmu(float(value)) if not entry.identity else value
    return out


def plant_block(name: str, path: str | os.PathLike[str], *, mapping: PlantMap | None = None,
                **kwargs: Any) -> Block:
    """A plant block: :class:`PlantBlock`, or :class:`MappedPlantBlock` when needed.

    A mapping that only renames keeps the direct :class:`PlantBlock` (and its fast path);
    one with gains or offsets gives a :class:`MappedPlantBlock`.
    """
    if mapping is None or mapping.identity:
        return PlantBlock(name, path, mapping=mapping, **kwargs)
    return MappedPlantBlock(name, path, mapping=mapping, **kwargs)


class PlantBlock(FMUBlock):
    """A plant FMU, checked against the plant interface on load.

    Parameters
    ----------
    name : str
        Block name.
    path : path-like
        The plant ``.fmu``.
    vector : bool
        True: ports ``U`` (4,) [u1..u4] and ``X`` (12,) in the paper's state order (and
        ``wind`` (3,) when ``wind``); False: one scalar port per variable, named as in the FMU.
    wind : bool
        Expose the wind inputs as ports (else they keep their start values).
    start : mapping, optional
        Start values, e.g. ``{"m": 0.64, "x0": 1.0}``.
    tolerance : float, optional
        Integration tolerance of the FMU.
    period : int
        Steps between runs (1: every base step).
    mapping : PlantMap, optional
        FMU names for the interface variables (names only: see :func:`plant_block` for
        gains and offsets).
    interface : {"cs", "me"}, optional
        The FMU's interface (default: its only one, else Co-Simulation).
    isolation : {"process", "none"}, optional
        In a host process of its own, or in this one (default: the run's policy decides;
        see :class:`~cosim_formation.fmu.block.FMUBlock`).
    call_timeout : float, optional
        The time limit of one FMI call of an isolated plant, s.

    """

    def __init__(
        self,
        name: str,
        path: str | os.PathLike[str],
        *,
        vector: bool = False,
        wind: bool = False,
        start: Mapping[str, Any] | None = None,
        tolerance: float | None = None,
        period: int = 1,
        mapping: PlantMap | None = None,
        interface: str | None = None,
        isolation: str | None = None,
        call_timeout: float | None = None,
    ) -> None:
        mapping = mapping or PlantMap()
        if not mapping.identity:
            raise PlantInterfaceError(f"block {name!r}: a mapping with gains or offsets needs "
                                      "MappedPlantBlock (use plant_block)")
        has_wind = check_plant_interface(load_description(path), where=f"block {name!r}",
                                         mapping=mapping)
        if wind and not has_wind:
            raise PlantInterfaceError(
                f"block {name!r}: wind inputs requested but the FMU lacks some of {list(WIND)}"
            )
        on = mapping.fmu_name
        in_names = [on(n) for n in INPUTS] + ([on(n) for n in WIND] if wind else [])
        if vector:
            inputs: Any = {"U": [on(n) for n in INPUTS]} | (
                {"wind": [on(n) for n in WIND]} if wind else {})
            outputs: Any = {"X": [on(n) for n in OUTPUTS]}
        else:
            inputs, outputs = in_names, [on(n) for n in OUTPUTS]
        super().__init__(name, path, inputs=inputs, outputs=outputs,
                         start=fmu_start_values(start, mapping), tolerance=tolerance,
                         period=period, interface=interface, isolation=isolation,
                         call_timeout=call_timeout)


class MappedPlantBlock(Block):
    """A plant FMU with its own units and signs: ports ``U`` (4,), ``X`` (12,) on the interface.

    The FMU runs in an inner :class:`FMUBlock` bound to private arrays in its own names;
    at each output the interface states are ``gain * FMU value + offset``, at each update
    the FMU's inputs are ``(interface value - offset) / gain``.

    Parameters
    ----------
    name, path, start, tolerance, period, interface, isolation, call_timeout
        As :class:`PlantBlock` (``start`` by interface name).
    mapping : PlantMap
        The mapping.
    vector : bool
        Must be True (the scenario's vector ports).
    wind : bool
        Must be False: wind inputs of a mapped plant keep their start values.

    """

    def __init__(self, name: str, path: str | os.PathLike[str], *, mapping: PlantMap,
                 vector: bool = True, wind: bool = False,
                 start: Mapping[str, Any] | None = None, tolerance: float | None = None,
                 period: int = 1, interface: str | None = None,
                 isolation: str | None = None, call_timeout: float | None = None) -> None:
        if not vector or wind:
            raise PlantInterfaceError(f"block {name!r}: a mapped plant has vector ports U, X "
                                      "and no wind ports")
        check_plant_interface(load_description(path), where=f"block {name!r}", mapping=mapping)
        on = mapping.fmu_name
        self.inner = FMUBlock(name, path, inputs={"U": [on(n) for n in INPUTS]},
                              outputs={"X": [on(n) for n in OUTPUTS]},
                              start=fmu_start_values(start, mapping), tolerance=tolerance,
                              period=period, interface=interface, isolation=isolation,
                              call_timeout=call_timeout)
        # U carries the interface's units, which leave u2..u4 open: any unit
        super().__init__(name, inputs=[Port("U", (4,), None)],
                         outputs=[Port("X", (12,), tuple(OUTPUTS.values()))], period=period)
        entries = [mapping.entry(n) for n in INPUTS]
        self._u_gain = np.array([e.gain for e in entries])
        self._u_offset = np.array([e.offset for e in entries])
        entries = [mapping.entry(n) for n in OUTPUTS]
        self._x_gain = np.array([e.gain for e in entries])
        self._x_offset = np.array([e.offset for e in entries])
        self._raw_u, self._raw_x = np.zeros(4), np.zeros(12)
        self.inner.bind({"U": self._raw_u}, {"X": self._raw_x})
        self.interface = self.inner.interface

    def on_bind(self) -> None:
        """Cache the views of the master's buffer."""
        self._u, self._x = self.u["U"], self.y["X"]

    def initialize(self, t0: float) -> None:
        """Initialise the FMU at ``t0`` (s), under the run's policy."""
        self.inner.policy = self.policy
        self.inner.start(t0)

    def details(self) -> dict[str, Any]:
        """Where the FMU ran (see :meth:`FMUBlock.details`)."""
        return self.inner.details()

    def output(self, t: float) -> None:
        """The interface states from the FMU's outputs."""
        self.inner.output(t)
        np.multiply(self._raw_x, self._x_gain, out=self._x)
        self._x += self._x_offset

    def update(self, t: float, h: float) -> None:
        """Convert the inputs, step the FMU from ``t`` to ``t + h``."""
        np.subtract(self._u, self._u_offset, out=self._raw_u)
        self._raw_u /= self._u_gain
        self.inner.update(t, h)

    def terminate(self) -> None:
        """Terminate and free the FMU."""
        self.inner.terminate()

    def close(self) -> None:
        """Free the FMU and delete its extracted folder."""
        self.inner.close()

    def get_state(self) -> bytes:
        """The FMU's serialised state."""
        return self.inner.get_state()

    def set_state(self, state: bytes) -> None:
        """Restore a state from :meth:`get_state`."""
        self.inner.set_state(state)

    def reset(self) -> None:
        """Reset the FMU to its state after initialisation."""
        self.inner.reset()
