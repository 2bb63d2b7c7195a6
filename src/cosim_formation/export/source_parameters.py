"""The start values of the source FMUs: from a scenario's tables, functions or schedules.

The schema tables (:mod:`cosim_formation.scenario.schema`) are read by their fields, so
that this package does not import the scenario package, through the functions the
scenario builder uses too (:mod:`cosim_formation.blocks`: ``function_from_terms``,
``disturbance_functions``, ``formation_schedule``).
Every function raises :class:`~cosim_formation.errors.ExportError` naming the scenario
key when a value does not fit the FMU.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from cosim_formation.blocks.disturbance import disturbance_functions
from cosim_formation.blocks.formation import formation_schedule
from cosim_formation.blocks.timefunctions import TimeFunction, function_from_terms
from cosim_formation.errors import BlockParameterError, ExportError
from cosim_formation.export.source_layout import (
    FunctionLayout,
    TermSlot,
    function_layout,
    function_parameters,
    merge_layouts,
)
from cosim_formation.export.source_specs import AXES, CHANNELS


# --- from the schema's tables (read by their fields) ----------------------------------
def command_functions(command: Any) -> tuple[TimeFunction, ...]:
    """The time functions of a ``[command]`` table (``schema.Command``): x, y, z.

    The scenario builder's (:func:`~cosim_formation.blocks.timefunctions.function_from_terms`).
    """
    try:
        return tuple(function_from_terms(getattr(command, a)) for a in AXES)
    except BlockParameterError as exc:
        raise ExportError(str(exc)) from exc


def command_layout(command: Any) -> tuple[FunctionLayout, ...]:
    """The exact layout of a ``[command]`` table's x, y, z."""
    return tuple(function_layout(f) for f in command_functions(command))


def disturbance_layout(items: Sequence[Any], vehicle: str, n: int
                       ) -> tuple[FunctionLayout, ...]:
    """The exact layout of the disturbance of ``vehicle`` on ``n`` channels."""
    return tuple(function_layout(f) for f in disturbance_functions(items, vehicle, n))


def formation_rows(formation: Any) -> int:
    """Rows of a ``[formation]`` table's schedule: the initial geometry and each switch."""
    return 1 + len(formation.switches)


# --- parameter values -----------------------------------------------------------------
def _grid(step: float) -> dict[str, float]:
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


def command_parameters(command: Any, *, step: float,
                       layout: Sequence[Sequence[TermSlot]] | None = None
                       ) -> dict[str, float]:
    """Start values of the command generator (and command stream) FMU for a ``[command]``.

    Parameters
    ----------
    command : schema.Command
        The scenario's ``[command]`` table.
    step : float
        ``[simulation] step``, s: the FMU's ``h``.
    layout : sequence of 3 FunctionLayout, optional
        The FMU's layout (default: :func:`command_layout` of ``command``).

    Returns
    -------
    dict of str to float
        ``h`` and every term parameter.

    Raises
    ------
    ExportError
        Terms that do not fit the layout (naming ``command.{axis}``), a value out of range.

    """
    return {**_grid(step), **functions_parameters(
        command_functions(command), names=AXES, layout=layout,
        where=[f"command.{a}" for a in AXES])}


def command_stream_parameters(command: Any, *, step: float,
                              layout: Sequence[Sequence[TermSlot]] | None = None
                              ) -> dict[str, float]:
    """Start values of the command stream FMU: those of :func:`command_parameters`."""
    return command_parameters(command, step=step, layout=layout)


def _disturbance_parameters(items: Sequence[Any], vehicle: str, *, n: int, names: Sequence[str],
                            kind: str, step: float,
                            layout: Sequence[Sequence[TermSlot]] | None) -> dict[str, float]:
    where = [f"disturbances.{kind} of {vehicle!r} on {name}" for name in names]
    return {**_grid(step), **functions_parameters(
        disturbance_functions(items, vehicle, n), names=names, layout=layout, where=where)}


def input_disturbance_parameters(items: Sequence[Any], vehicle: str, *, step: float,
                                 layout: Sequence[Sequence[TermSlot]] | None = None
                                 ) -> dict[str, float]:
    """Start values of ``vehicle``'s input disturbance FMU from ``[[disturbances.input]]``.

    ``layout``: the FMU's 4 layouts (default: :func:`disturbance_layout` ``(items,
    vehicle, 4)``). Raises ExportError as :func:`command_parameters`.
    """
    return _disturbance_parameters(items, vehicle, n=4, names=CHANNELS, kind="input",
                                   step=step, layout=layout)


def output_disturbance_parameters(items: Sequence[Any], vehicle: str, *, step: float,
                                  layout: Sequence[Sequence[TermSlot]] | None = None
                                  ) -> dict[str, float]:
    """Start values of ``vehicle``'s output disturbance FMU from ``[[disturbances.output]]``.

    ``layout``: the FMU's 3 layouts (default: :func:`disturbance_layout` ``(items,
    vehicle, 3)``). Raises ExportError as :func:`command_parameters`.
    """
    return _disturbance_parameters(items, vehicle, n=3, names=AXES, kind="output",
                                   step=step, layout=layout)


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
    values = _grid(step)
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


def formation_parameters(formation: Any, followers: Sequence[str], *, step: float,
                         rows: int | None = None) -> dict[str, float]:
    """Start values of the formation FMU for a ``[formation]`` table (``schema.Formation``).

    The schedule is the scenario builder's: the initial ``separation`` at time 0, then
    each switch. ``followers``: the FMU's, in order (the scenario's followers);
    ``rows``: the FMU's (default :func:`formation_rows`). Raises ExportError as
    :func:`schedule_parameters`.
    """
    return schedule_parameters(formation_schedule(formation), followers, step=step, rows=rows,
                               where="formation.switches")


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


# --- a whole scenario -----------------------------------------------------------------
@dataclass(frozen=True)
class ScenarioSources:
    """What a scenario's source FMUs are: their sizes and every instance's start values.

    One command FMU (generator and stream share layout and values), one formation FMU,
    and one input and one output disturbance FMU whose layouts carry every vehicle's.

    Attributes
    ----------
    command_layout : tuple of FunctionLayout
        x, y, z.
    input_layout, output_layout : tuple of FunctionLayout
        u1..u4 and x, y, z: merged over the vehicles.
    followers : tuple of str
        The formation FMU's followers (the scenario's, in file order; empty: none).
    rows : int
        The formation FMU's rows.
    command : dict of str to float
        Start values of the command generator and command stream FMUs.
    formation : dict of str to float
        Start values of the formation FMU (empty without followers).
    input, output : dict of str to dict of str to float
        Vehicle -> start values of its input / output disturbance FMU.

    """

    command_layout: tuple[FunctionLayout, ...]
    input_layout: tuple[FunctionLayout, ...]
    output_layout: tuple[FunctionLayout, ...]
    followers: tuple[str, ...]
    rows: int
    command: dict[str, float]
    formation: dict[str, float]
    input: dict[str, dict[str, float]]
    output: dict[str, dict[str, float]]


def _merged(items: Sequence[Any], vehicles: Sequence[str], n: int
            ) -> tuple[FunctionLayout, ...]:
    layouts = [disturbance_layout(items, v, n) for v in vehicles]
    return tuple(merge_layouts(*(layout[c] for layout in layouts)) for c in range(n))


def scenario_sources(scenario: Any) -> ScenarioSources:
    """The source FMUs of a validated scenario (``schema.Scenario``, read by its fields).

    Raises
    ------
    ExportError
        A value the FMUs cannot carry, naming its key.

    """
    sc = scenario
    step = sc.simulation.step
    vehicles = [v.name for v in sc.vehicles]
    followers = tuple(v.name for v in sc.vehicles if v.role == "follower")
    dist = sc.disturbances
    layouts = {"input": _merged(dist.input, vehicles, 4),
               "output": _merged(dist.output, vehicles, 3)}
    command_layout_ = command_layout(sc.command)
    return ScenarioSources(
        command_layout=command_layout_, input_layout=layouts["input"],
        output_layout=layouts["output"], followers=followers,
        rows=formation_rows(sc.formation),
        command=command_parameters(sc.command, step=step, layout=command_layout_),
        formation=formation_parameters(sc.formation, followers, step=step)
        if followers else {},
        input={v: input_disturbance_parameters(dist.input, v, step=step,
                                               layout=layouts["input"]) for v in vehicles},
        output={v: output_disturbance_parameters(dist.output, v, step=step,
                                                 layout=layouts["output"])
                for v in vehicles})
