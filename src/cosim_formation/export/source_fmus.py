"""The source-like blocks of the diagram as FMI 2.0 / 3.0 Co-Simulation FMUs.

The command generator, the command stream ``[r, dr/dt]``, a constant, the formation
geometry with its switches, and the input and output disturbances, each as an FMU whose
parameters are a scenario's values (see docs/block-fmus.md, "Sources"). The build fixes
only sizes: the layout of each time function (:mod:`cosim_formation.export.source_layout`),
the followers and rows of a formation, the size of a constant. The FMUs are one
hand-written C core (``c/source_core.c``, ``c/timefn_core.c``) on the generic FMI shells;
their outputs are the Python blocks' outputs at the same times, bit for bit.

The ``*_parameters`` functions map a scenario's values to the FMU's start values: from
the schema tables (:mod:`cosim_formation.scenario.schema`: read by their fields, so that
this package does not import the scenario package) or, for the ``*_of`` functions, from
the Python blocks' own time functions.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cosim_formation.blocks.command import COMMAND_STREAM_UNITS
from cosim_formation.blocks.timefunctions import Ramp, Sine, Step, Term, TimeFunction, Waypoints
from cosim_formation.blocks.units import (
    INPUT_NAMES,
    INPUT_UNITS,
    OUTPUT_NAMES,
    OUTPUT_UNITS,
    POSITION_INDEX,
    STATE_UNITS,
)
from cosim_formation.errors import ExportError
from cosim_formation.export.source_build import (
    SourceSpec,
    Variable,
    build_source_fmu,
    grid_parameter,
    with_starts,
)
from cosim_formation.export.source_layout import (
    KIND_CODES,
    TIME_FIELDS,
    FunctionLayout,
    TermSlot,
    function_layout,
    function_parameters,
    merge_layouts,
    term_values,
)

__all__ = [
    "AXES",
    "CHANNELS",
    "FunctionLayout",
    "ScenarioSources",
    "TermSlot",
    "build_command_fmu",
    "build_command_stream_fmu",
    "build_constant_fmu",
    "build_formation_fmu",
    "build_input_disturbance_fmu",
    "build_output_disturbance_fmu",
    "command_functions",
    "command_layout",
    "command_parameters",
    "command_spec",
    "command_stream_parameters",
    "command_stream_spec",
    "constant_parameters",
    "constant_spec",
    "disturbance_functions",
    "disturbance_layout",
    "formation_parameters",
    "formation_rows",
    "formation_spec",
    "function_layout",
    "functions_parameters",
    "input_disturbance_parameters",
    "input_disturbance_spec",
    "merge_layouts",
    "output_disturbance_parameters",
    "output_disturbance_spec",
    "scenario_sources",
    "schedule_parameters",
]

#: The functions' names in the FMUs: the command's and output disturbance's axes, the
#: input disturbance's channels.
AXES = tuple(OUTPUT_NAMES)
CHANNELS = tuple(INPUT_NAMES)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


# --- the specs ------------------------------------------------------------------------
def _rate_unit(unit: str | None) -> str | None:
    if unit is None:
        return None
    if unit.endswith("/s2"):
        return unit[:-1] + "3"
    return unit + "2" if unit.endswith("/s") else unit + "/s"


def _field_unit(field_: str, unit: str | None) -> str | None:
    base = field_.split("[")[0]
    if base in TIME_FIELDS or base == "times":
        return "s"
    return {"slope": _rate_unit(unit), "omega": "rad/s", "phase": "rad"}.get(base, unit)


def _term_parameters(layouts: Sequence[FunctionLayout], names: Sequence[str],
                     units: Sequence[str | None]) -> tuple[list[Variable], dict[str, list[int]]]:
    """The terms' parameters (after ``h``) and the core's term tables."""
    params: list[Variable] = []
    first, kinds, refs, knots = [0], [], [], []
    for layout, name, unit in zip(layouts, names, units, strict=True):
        for j, slot in enumerate(layout):
            kinds.append(KIND_CODES[slot.kind])
            refs.append(1 + len(params))
            knots.append(slot.knots)
            for field_, unused in zip(slot.fields, term_values(None, slot), strict=True):
                base = field_.split("[")[0]
                params.append(Variable(
                    f"{name}__{j + 1}__{field_}", "parameter", unused,
                    _field_unit(field_, unit), f"{slot.kind} term {j + 1} of {name}: {base}",
                    never=base in TIME_FIELDS))
        first.append(len(kinds))
    tables = {"SRC_FIRST_TERM": first, "SRC_TERM_KIND": kinds, "SRC_TERM_VR": refs,
              "SRC_TERM_KNOTS": knots}
    return params, tables


def _check_layouts(layouts: Sequence[Sequence[TermSlot]], n: int, block: str
                   ) -> tuple[FunctionLayout, ...]:
    checked = tuple(tuple(layout) for layout in layouts)
    if len(checked) != n:
        raise ExportError(f"{block} FMU: expected {n} function layouts, got {len(checked)}")
    for layout in checked:
        for slot in layout:
            if not isinstance(slot, TermSlot):
                raise ExportError(f"{block} FMU: a layout holds {slot!r}, not a TermSlot")
    return checked


def _functions_spec(layouts: Sequence[FunctionLayout], *, names: Sequence[str],
                    units: Sequence[str | None], description: str, outputs: list[Variable],
                    inputs: Sequence[Variable] = (), add: bool = False,
                    targets: Sequence[int], rate_targets: Sequence[int] | None = None,
                    copy: Sequence[int] | None = None,
                    alias: Sequence[int] | None = None) -> SourceSpec:
    params, tables = _term_parameters(layouts, names, units)
    ny = len(outputs)
    tables.update(SRC_TARGET=list(targets),
                  SRC_RATE_TARGET=list(rate_targets or [-1] * len(names)),
                  SRC_COPY=list(copy or [-1] * ny), SRC_ALIAS=list(alias or [-1] * ny))
    return SourceSpec(kind="functions", description=description,
                      parameters=(grid_parameter(), *params), inputs=tuple(inputs),
                      outputs=tuple(outputs),
                      defines={"SRC_N_FUNCTIONS": len(names),
                               "SRC_N_TERMS": len(tables["SRC_TERM_KIND"]),
                               "SRC_ADD": int(add)},
                      tables=tables)


def _elements(name: str, units: Sequence[str | None], causality: str, description: str,
              depends: Sequence[int | None] | None = None) -> list[Variable]:
    return [Variable(f"{name}[{i + 1}]", causality, 0.0 if causality == "input" else None,
                     unit, f"{description}, element {i + 1}",
                     depends=None if depends is None else depends[i])
            for i, unit in enumerate(units)]


def command_spec(layout: Sequence[Sequence[TermSlot]]) -> SourceSpec:
    """The command generator: ``r[1..3]`` from the functions x, y, z."""
    layouts = _check_layouts(layout, 3, "command")
    return _functions_spec(layouts, names=AXES, units=OUTPUT_UNITS,
                           description="Command generator: r(t), a sum of steps, ramps, "
                           "sines and waypoints per axis",
                           outputs=_elements("r", OUTPUT_UNITS, "output", "command r"),
                           targets=range(3))


def command_stream_spec(layout: Sequence[Sequence[TermSlot]]) -> SourceSpec:
    """The command stream: ``c[1..6]`` = [r, dr/dt] from the functions x, y, z."""
    layouts = _check_layouts(layout, 3, "command stream")
    return _functions_spec(layouts, names=AXES, units=OUTPUT_UNITS,
                           description="Command stream: [r(t), dr/dt(t)] for model-based "
                           "delay compensation",
                           outputs=_elements("c", COMMAND_STREAM_UNITS, "output",
                                             "[r, dr/dt]"),
                           targets=range(3), rate_targets=range(3, 6))


def input_disturbance_spec(layout: Sequence[Sequence[TermSlot]]) -> SourceSpec:
    """The input disturbance: ``u_out = u_in + d(t)``, functions u1..u4."""
    layouts = _check_layouts(layout, 4, "input disturbance")
    return _functions_spec(
        layouts, names=CHANNELS, units=INPUT_UNITS,
        description="Input disturbance: u_out = u_in + d(t) (direct feedthrough)",
        inputs=_elements("u_in", INPUT_UNITS, "input", "plant input from the controller"),
        outputs=_elements("u_out", INPUT_UNITS, "output", "disturbed plant input",
                          depends=range(4)),
        add=True, targets=range(4), copy=range(4))


def output_disturbance_spec(layout: Sequence[Sequence[TermSlot]]) -> SourceSpec:
    """The output disturbance: d(t) on x, y, z of the state; ``y_out`` the positions."""
    layouts = _check_layouts(layout, 3, "output disturbance")
    n = len(STATE_UNITS)
    outputs = _elements("x_out", STATE_UNITS, "output", "disturbed state",
                        depends=range(n))
    outputs += _elements("y_out", OUTPUT_UNITS, "output", "disturbed position",
                         depends=POSITION_INDEX)
    return _functions_spec(
        layouts, names=AXES, units=OUTPUT_UNITS,
        description="Output disturbance: d(t) added to x, y, z of the state (direct "
        "feedthrough)",
        inputs=_elements("x_in", STATE_UNITS, "input", "plant state"), outputs=outputs,
        add=True, targets=POSITION_INDEX, copy=[*range(n), -1, -1, -1],
        alias=[-1] * n + list(POSITION_INDEX))


def formation_spec(followers: Sequence[str], rows: int) -> SourceSpec:
    """The formation geometry: ``rows`` rows of separations for ``followers``."""
    followers = list(followers)
    bad = [f for f in followers if not isinstance(f, str) or not _NAME.match(f)]
    if not followers or bad or len(set(followers)) != len(followers):
        raise ExportError(f"formation FMU: followers must be distinct names (letters, "
                          f"digits, _), at least one; got {followers}")
    if not isinstance(rows, int) or rows < 1:
        raise ExportError(f"formation FMU: rows must be an integer >= 1, got {rows!r}")
    params = [grid_parameter()]
    params += [Variable(f"time[{r + 1}]", "parameter", 0.0 if r == 0 else math.inf, "s",
                        f"row {r + 1} holds from this time on (+inf: unused)", never=True)
               for r in range(rows)]
    for r in range(rows):
        for f in followers:
            params += [Variable(f"{f}__separation[{r + 1},{e + 1}]", "parameter", 0.0,
                                OUTPUT_UNITS[e], f"separation of {f} in row {r + 1}")
                       for e in range(3)]
    outputs = [Variable(f"{f}[{e + 1}]", "output", None, OUTPUT_UNITS[e],
                        f"separation of {f} from the leader in force")
               for f in followers for e in range(3)]
    return SourceSpec(kind="formation", description="Formation geometry: each follower's "
                      "separation from the leader, switching at given times",
                      parameters=tuple(params), outputs=tuple(outputs),
                      defines={"SRC_N_ROWS": rows, "SRC_N_COLUMNS": 3 * len(followers),
                               "SRC_VR_TIME": 1, "SRC_VR_TABLE": 1 + rows})


def constant_spec(size: int, unit: str | Sequence[str | None] | None = None) -> SourceSpec:
    """A constant: ``y[i] = value[i]``."""
    if not isinstance(size, int) or size < 1:
        raise ExportError(f"constant FMU: size must be an integer >= 1, got {size!r}")
    units = [unit] * size if unit is None or isinstance(unit, str) else list(unit)
    if len(units) != size:
        raise ExportError(f"constant FMU: {len(units)} units for size {size}")
    params = [grid_parameter(), *[Variable(f"value[{i + 1}]", "parameter", 0.0, u,
                                           f"the value, element {i + 1}")
                                  for i, u in enumerate(units)]]
    return SourceSpec(kind="constant", description="Constant: y = value",
                      parameters=tuple(params),
                      outputs=tuple(_elements("y", units, "output", "the value")),
                      defines={"SRC_VR_VALUE": 1})


# --- builders -------------------------------------------------------------------------
def _build(spec: SourceSpec, path: Path | str, *, fmi_version: int,
           start: Mapping[str, float] | None, identifier: str) -> Path:
    return build_source_fmu(with_starts(spec, start or {}), Path(path),
                            fmi_version=fmi_version, identifier=identifier)


def build_command_fmu(layout: Sequence[Sequence[TermSlot]], path: Path | str, *,
                      fmi_version: int = 2, start: Mapping[str, float] | None = None,
                      identifier: str = "CommandGenerator") -> Path:
    """Build the command generator FMU (outputs ``r[1..3]``, m).

    Parameters
    ----------
    layout : sequence of 3 FunctionLayout
        The terms of x, y and z (:func:`command_layout` of a scenario's command).
    path : Path or str
        The ``.fmu`` to write (replaced only once the new one is whole and valid).
    fmi_version : {2, 3}
        FMI 2.0 or 3.0 Co-Simulation.
    start : mapping of str to float, optional
        Start values of parameters (e.g. :func:`command_parameters`); the others: 0, the
        times +inf (the unused terms), ``h`` 0.
    identifier : str
        The model identifier (the binary's name).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ExportError
        A layout the FMU cannot carry, an unknown name in ``start``, a compiler failure
        or an FMU that fails fmpy's validation.

    """
    return _build(command_spec(layout), path, fmi_version=fmi_version, start=start,
                  identifier=identifier)


def build_command_stream_fmu(layout: Sequence[Sequence[TermSlot]], path: Path | str, *,
                             fmi_version: int = 2, start: Mapping[str, float] | None = None,
                             identifier: str = "CommandStream") -> Path:
    """Build the command stream FMU (outputs ``c[1..6]`` = [r, dr/dt]).

    The same layout and parameters as :func:`build_command_fmu`.
    """
    return _build(command_stream_spec(layout), path, fmi_version=fmi_version, start=start,
                  identifier=identifier)


def build_input_disturbance_fmu(layout: Sequence[Sequence[TermSlot]], path: Path | str, *,
                                fmi_version: int = 2,
                                start: Mapping[str, float] | None = None,
                                identifier: str = "InputDisturbance") -> Path:
    """Build the input disturbance FMU (``u_in[1..4]`` -> ``u_out[1..4]``).

    ``layout``: 4 function layouts, for u1 (N), u2..u4 (rad/s^2); a function without
    terms copies its input. Otherwise as :func:`build_command_fmu`.
    """
    return _build(input_disturbance_spec(layout), path, fmi_version=fmi_version,
                  start=start, identifier=identifier)


def build_output_disturbance_fmu(layout: Sequence[Sequence[TermSlot]], path: Path | str, *,
                                 fmi_version: int = 2,
                                 start: Mapping[str, float] | None = None,
                                 identifier: str = "OutputDisturbance") -> Path:
    """Build the output disturbance FMU (``x_in[1..12]`` -> ``x_out[1..12]``, ``y_out[1..3]``).

    ``layout``: 3 function layouts, for x, y, z (m). Otherwise as :func:`build_command_fmu`.
    """
    return _build(output_disturbance_spec(layout), path, fmi_version=fmi_version,
                  start=start, identifier=identifier)


def build_formation_fmu(followers: Sequence[str], rows: int, path: Path | str, *,
                        fmi_version: int = 2, start: Mapping[str, float] | None = None,
                        identifier: str = "FormationGeometry") -> Path:
    """Build the formation geometry FMU (outputs ``{follower}[1..3]``, m).

    Parameters
    ----------
    followers : sequence of str
        The followers, in order (their names are the outputs').
    rows : int
        Rows of the schedule it carries: the initial geometry and the switches (a
        schedule with fewer fits: its unused rows have time +inf).
    path, fmi_version, start, identifier
        As :func:`build_command_fmu`.

    """
    return _build(formation_spec(followers, rows), path, fmi_version=fmi_version,
                  start=start, identifier=identifier)


def build_constant_fmu(size: int, path: Path | str, *,
                       unit: str | Sequence[str | None] | None = None, fmi_version: int = 2,
                       start: Mapping[str, float] | None = None,
                       identifier: str = "Constant") -> Path:
    """Build a constant FMU: parameters ``value[1..size]``, outputs ``y[1..size]``.

    ``unit``: one unit for every element, one per element, or None.
    """
    return _build(constant_spec(size, unit), path, fmi_version=fmi_version, start=start,
                  identifier=identifier)


# --- from the schema's tables (read by their fields) ----------------------------------
def _term(table: Any) -> Term:
    kind = table.kind
    if kind == "step":
        return Step(table.value, table.start, table.duration)
    if kind == "ramp":
        return Ramp(table.slope, table.start, table.stop)
    if kind == "sine":
        return Sine(table.amplitude, table.omega, table.phase, table.bias, table.start)
    if kind == "waypoints":
        return Waypoints(tuple(table.times), tuple(table.points))
    raise ExportError(f"command term kind {kind!r}; allowed step, ramp, sine, waypoints")


def command_functions(command: Any) -> tuple[TimeFunction, ...]:
    """The time functions of a ``[command]`` table (``schema.Command``): x, y, z.

    The same functions as the scenario builder's command generator.
    """
    return tuple(TimeFunction(tuple(_term(t) for t in getattr(command, a))) for a in AXES)


def command_layout(command: Any) -> tuple[FunctionLayout, ...]:
    """The exact layout of a ``[command]`` table's x, y, z."""
    return tuple(function_layout(f) for f in command_functions(command))


def _per_channel(value: Any, n: int) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value] * n


def disturbance_functions(items: Sequence[Any], vehicle: str, n: int
                          ) -> tuple[TimeFunction, ...]:
    """The disturbance of ``vehicle`` on each of ``n`` channels (4 input, 3 output).

    ``items``: the ``[[disturbances.input]]`` or ``[[disturbances.output]]`` tables; each
    non-zero value of an item for the vehicle is a step (a pulse with a duration) on its
    channel, in item order: the scenario builder's functions.
    """
    terms: list[list[Term]] = [[] for _ in range(n)]
    for item in items:
        if item.vehicle != vehicle:
            continue
        starts = _per_channel(item.start, n)
        durations = _per_channel(item.duration, n)
        for i in range(n):
            if item.value[i] != 0.0:
                terms[i].append(Step(item.value[i], starts[i], durations[i]))
    return tuple(TimeFunction(tuple(t)) for t in terms)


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
    schedule = [(0.0, dict(formation.separation))]
    schedule += [(s.time, dict(s.separation)) for s in formation.switches]
    return schedule_parameters(schedule, followers, step=step, rows=rows,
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
