"""The parameter values of the source cores, and the source blocks' :class:`CoreForm` s.

What makes a configured source core (:mod:`cosim_formation.blocks.sources.spec`) the
block it is built for: the terms of its time functions in their slots
(:func:`functions_parameters`), the rows of a formation schedule
(:func:`schedule_parameters`), a constant's values (:func:`constant_parameters`). Every
function raises :class:`~cosim_formation.errors.ExportError` naming the block and the
function when a value does not fit the core.

A block's form is one kind of configuration of ``source_core.c`` with its values: sums
of time functions (the command generator, the command stream, the disturbances,
:func:`functions_form`), a formation schedule (:func:`formation_form`), a constant
(:func:`constant_form`). Each configures the core exactly for the block (the exact
layout of each of its time functions, its rows) and gives the block's values, with the
master's base step as the core's time grid ``h``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

from cosim_formation.blocks.sources.layout import (
    FunctionLayout,
    TermSlot,
    function_layout,
    function_parameters,
)
from cosim_formation.blocks.sources.spec import (
    SourceSpec,
    constant_spec,
    core_spec,
    formation_spec,
)
from cosim_formation.blocks.sources.timefunctions import TimeFunction
from cosim_formation.errors import ExportError
from cosim_formation.master.forms import CoreForm


def grid(step: float) -> dict[str, float]:
    """The core's time grid ``h``: the master's base step, s."""
    step = float(step)
    if not (math.isfinite(step) and step >= 0.0):
        raise ExportError(f"simulation.step: {step!r}; the FMU's h must be finite and >= 0")
    return {"h": step}


def functions_parameters(functions: Sequence[TimeFunction], *, names: Sequence[str],
                         layout: Sequence[Sequence[TermSlot]] | None = None,
                         where: Sequence[str] | None = None) -> dict[str, float]:
    """The term parameters that make an FMU's functions ``names`` the given functions.

    Parameters
    ----------
    functions : sequence of TimeFunction
        One per name.
    names : sequence of str
        The functions' names in the FMU (:data:`AXES`, :data:`CHANNELS`).
    layout : sequence of FunctionLayout, optional
        The FMU's layouts; None: each function's exact layout.
    where : sequence of str, optional
        The scenario key of each function, for messages (default: the names).

    Raises
    ------
    ExportError
        A function that does not fit its layout, or a value out of the FMU's range.

    """
    functions = list(functions)
    layouts = [function_layout(f) for f in functions] if layout is None else \
        [tuple(x) for x in layout]
    keys = list(where) if where is not None else list(names)
    if not len(functions) == len(names) == len(layouts) == len(keys):
        raise ExportError(f"source FMU: {len(functions)} functions for the names "
                          f"{list(names)} and {len(layouts)} layouts")
    values: dict[str, float] = {}
    for f, name, lay, key in zip(functions, names, layouts, keys, strict=True):
        values.update(function_parameters(f, lay, name=name, where=key))
    return values


def schedule_parameters(schedule: Sequence[tuple[float, Mapping[str, Sequence[float]]]],
                        followers: Sequence[str], *, step: float, rows: int | None = None,
                        where: str = "formation") -> dict[str, float]:
    """Start values of the formation FMU for a :class:`FormationGeometry` schedule.

    Parameters
    ----------
    schedule : sequence of (float, mapping of str to (x, y, z))
        Switching times (s, increasing) with the separations (m) that change then; every
        follower named in the first row.
    followers : sequence of str
        The FMU's followers, in order.
    step : float
        The FMU's ``h``, s.
    rows : int, optional
        The FMU's rows (default: the schedule's); the unused rows get time +inf.
    where : str
        The scenario key, for messages.

    Raises
    ------
    ExportError
        More rows than the FMU has, a follower the FMU does not know or one missing from
        the first row, times that do not increase, a value that is not finite.

    """
    rows = len(schedule) if rows is None else rows
    if not schedule or len(schedule) > rows:
        raise ExportError(f"{where}: {len(schedule)} rows (initial geometry + switches); "
                          f"the FMU carries 1 to {rows}")
    values = grid(step)
    current: dict[str, tuple[float, ...]] = {}
    last = -math.inf
    for r in range(rows):
        if r < len(schedule):
            time, separations = float(schedule[r][0]), schedule[r][1]
            unknown = sorted(set(separations) - set(followers))
            if unknown:
                raise ExportError(f"{where}: row {r + 1} names {unknown}, not followers of "
                                  f"the FMU ({list(followers)})")
            if not math.isfinite(time) or time <= last:
                raise ExportError(f"{where}: the time of row {r + 1}, {time!r}, must be "
                                  "finite and after the row before it")
            last = time
            for f, value in separations.items():
                sep = tuple(float(x) for x in value)
                if len(sep) != 3 or not all(math.isfinite(x) for x in sep):
                    raise ExportError(f"{where}: row {r + 1}: the separation of {f} must be "
                                      f"3 finite numbers, got {list(value)}")
                current[f] = sep
            missing = [f for f in followers if f not in current]
            if missing:
                raise ExportError(f"{where}: the first row does not name {missing}")
        else:
            time = math.inf
        values[f"time[{r + 1}]"] = time
        for f in followers:
            for e in range(3):
                values[f"{f}__separation[{r + 1},{e + 1}]"] = current[f][e]
    return values


def constant_parameters(value: Sequence[float]) -> dict[str, float]:
    """Start values of a constant FMU: ``value[i]``.

    Raises
    ------
    ExportError
        A value that is not finite.

    """
    values = [float(x) for x in value]
    if not all(math.isfinite(x) for x in values):
        raise ExportError(f"constant: every value must be finite, got {values}")
    return {f"value[{i + 1}]": x for i, x in enumerate(values)}


def functions_form(block: str, identifier: str,
                   spec: Callable[[Sequence[FunctionLayout]], SourceSpec],
                   functions: Sequence[TimeFunction], *, names: Sequence[str],
                   step: float) -> CoreForm:
    """The core of a block whose outputs are sums of ``functions`` (named ``names``)."""
    layouts = [function_layout(f) for f in functions]
    values = {**grid(step), **functions_parameters(
        functions, names=names, where=[f"block {block!r}, {name}" for name in names])}
    return CoreForm(core_spec(spec(layouts), identifier=identifier), values)


def formation_form(block: str, schedule: Sequence[tuple[float, dict[str, list[float]]]],
                   followers: Sequence[str], *, step: float) -> CoreForm:
    """The core of a formation geometry with ``schedule`` (every row names every follower)."""
    spec = formation_spec(followers, len(schedule))
    values = schedule_parameters(schedule, followers, step=step, where=f"block {block!r}")
    return CoreForm(core_spec(spec, identifier="FormationGeometry"), values)


def constant_form(value: Sequence[float], unit: str | Sequence[str | None] | None, *,
                  step: float) -> CoreForm:
    """The core of a constant (no time: it does not advance)."""
    spec = constant_spec(len(value), unit)
    return CoreForm(core_spec(spec, identifier="Constant"),
                    {**grid(step), **constant_parameters(value)}, update=False)
