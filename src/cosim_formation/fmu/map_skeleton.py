"""A ready plant map for an FMU at hand: each interface variable on the FMU's own names.

:func:`skeleton` writes the TOML of a :class:`~cosim_formation.fmu.plant_map.PlantMap`
(``--plant-map VEHICLE=FILE``, or a vehicle's ``plant_map`` table) from an FMU's model
description: an interface variable the FMU has under its own name maps to it; one it
lacks maps to the FMU variable of the right causality with the closest name
(:func:`difflib.get_close_matches`), or is left to fill in (``name = "?"``); a variable
without a unit gets the interface's (``unit = "m"``: the map declares it); a unit that
differs gets the conversion when it is a known one (cm -> m: ``gain = 0.01``). Wind inputs
the FMU lacks are listed as ``absent``. ``cosim-formation fmu plant-map FMU`` prints it,
and the plant interface's refusal shows the entries a plant needs.
"""

from __future__ import annotations

import difflib
import json
import math

from fmpy.model_description import ModelDescription

from cosim_formation.fmu.description import variable_unit, variables_by_name
from cosim_formation.fmu.plant_map import INPUTS, OUTPUTS, PARAMETERS, WIND

#: (FMU unit, interface unit) -> gain: interface value = gain * FMU value
CONVERSIONS = {("cm", "m"): 0.01, ("mm", "m"): 0.001, ("km", "m"): 1000.0,
               ("cm/s", "m/s"): 0.01, ("mm/s", "m/s"): 0.001, ("km/h", "m/s"): 1 / 3.6,
               ("deg", "rad"): math.pi / 180, ("deg/s", "rad/s"): math.pi / 180,
               ("kN", "N"): 1000.0, ("mN", "N"): 0.001}
#: the placeholder of a name the FMU does not offer
UNKNOWN = "?"


def _wanted() -> list[tuple[str, str, str | None]]:
    """(interface name, causality, unit) of every variable of the plant interface."""
    return ([(n, "input", u) for n, u in INPUTS.items()]
            + [(n, "input", u) for n, u in WIND.items()]
            + [(n, "output", u) for n, u in OUTPUTS.items()]
            + [(n, "parameter", None) for n in PARAMETERS])


def entries(md: ModelDescription) -> tuple[dict[str, dict[str, object]], list[str], dict[str,
                                                                                         str]]:
    """The map's entries (interface name -> table), the absent winds, and a note per entry."""
    variables = variables_by_name(md)
    out: dict[str, dict[str, object]] = {}
    notes: dict[str, str] = {}
    absent = []
    taken: set[str] = set()
    for name, causality, unit in _wanted():
        var = variables.get(name)
        if var is None or var.causality != causality:
            pool = [v.name for v in md.modelVariables
                    if v.causality == causality and v.name not in taken
                    and v.name not in dict.fromkeys(n for n, _, _ in _wanted())]
            close = difflib.get_close_matches(name, pool, n=1, cutoff=0.5)
            if name in WIND and not close:
                absent.append(name)
                continue
            var = variables.get(close[0]) if close else None
            if var is None:
                out[name] = {"name": UNKNOWN}
                notes[name] = f"no {causality} found: give the FMU's variable"
                continue
            notes[name] = f"the closest {causality}: check it"
        taken.add(var.name)
        entry: dict[str, object] = {"name": var.name}
        have = variable_unit(var)
        if unit is not None and have != unit:
            if have is None:
                entry["unit"] = unit
                notes[name] = (notes.get(name, "") + "; " if name in notes else "") + \
                    f"the FMU declares no unit: this map says it is {unit}"
            else:
                gain = CONVERSIONS.get((have, unit))
                entry["gain"] = 1.0 if gain is None else gain
                entry["unit"] = have
                if gain is None:
                    notes[name] = f"unit {have}: set gain so that {unit} = gain * {have}"
        out[name] = entry
    return out, absent, notes


def skeleton(md: ModelDescription, *, source: str = "", complete: bool = True) -> str:
    """The TOML text of a plant map for the FMU (see the module docstring).

    Parameters
    ----------
    md : ModelDescription
        The FMU's model description.
    source : str
        The FMU file, named in the heading comment.
    complete : bool
        Every interface variable (True), or only those that need an entry.

    """
    table, absent, notes = entries(md)
    lines = [f"# plant map for {md.modelName}" + (f" ({source})" if source else "")
             + ": interface variable = the FMU's variable,",
             "# interface value = gain * FMU value + offset (see docs/fmus.md)"]
    if absent:
        lines.append(f"absent = {json.dumps(absent)}")
    lines += ["", "[variables]"]
    for name, entry in table.items():
        if not complete and entry == {"name": name} and name not in notes:
            continue
        cells = ", ".join(f"{k} = {json.dumps(v) if isinstance(v, str) else repr(v)}"
                          for k, v in entry.items())
        note = f"  # {notes[name]}" if name in notes else ""
        lines.append(f"{name} = {{ {cells} }}{note}")
    return "\n".join(lines) + "\n"
