"""The source cores' configurations: each source kind's variables and tables.

One C core (``source_core.c``, on ``timefn_core.c``, beside this module) serves the
command generator, the command stream, a constant, the formation geometry and the input
and output disturbances. A :class:`SourceSpec` lists a configuration's parameters (``h``
first, then the terms' or the rows' values), inputs and outputs, and the tables
``source_core.c`` reads (which terms each output sums, which input it copies);
:func:`core_spec` makes it the :class:`~cosim_formation.native.core.CoreSpec` that the
compiled loop and the FMU builder take. The names are those of docs/block-fmus.md.
Value references: the Reals from 0, the parameters (``h`` first), the inputs, the
outputs.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from cosim_formation.blocks.sources.layout import (
    KIND_CODES as TERM_CODES,
)
from cosim_formation.blocks.sources.layout import (
    TIME_FIELDS,
    FunctionLayout,
    TermSlot,
    term_values,
)
from cosim_formation.blocks.sources.timefunctions import TIME_EPS
from cosim_formation.blocks.units import (
    COMMAND_STREAM_UNITS,
    INPUT_NAMES,
    INPUT_UNITS,
    OUTPUT_NAMES,
    OUTPUT_UNITS,
    POSITION_INDEX,
    STATE_UNITS,
)
from cosim_formation.errors import ExportError
from cosim_formation.native.core import CoreSpec, c_array
from cosim_formation.native.core import Variable as CoreVariable

#: The core's C file and the time functions' C, beside this module.
CORE = Path(__file__).with_name("source_core.c")
TIMEFN = (Path(__file__).with_name("timefn_core.c"), Path(__file__).with_name("timefn_core.h"))
#: ``SRC_KIND`` of ``source_core.c``.
KIND_CODES = {"functions": 1, "constant": 2, "formation": 3}
#: The functions' names in the cores: the command's and output disturbance's axes, the
#: input disturbance's channels.
AXES = tuple(OUTPUT_NAMES)
CHANNELS = tuple(INPUT_NAMES)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Variable:
    """One Real variable of a source FMU.

    ``depends``: for an output, the index (among the inputs) of the one input it depends
    on at the same instant (direct feedthrough), or None. ``never``: a parameter that is a
    time, for which +inf means never.
    """

    name: str
    causality: str            # "parameter", "input" or "output"
    start: float | None = None
    unit: str | None = None
    description: str = ""
    depends: int | None = None
    never: bool = False


@dataclass(frozen=True)
class SourceSpec:
    """What a source FMU is: its kind, variables and the core's tables.

    Attributes
    ----------
    kind : {"functions", "constant", "formation"}
        ``SRC_KIND`` of the core.
    description : str
        The model description's ``description``.
    parameters, inputs, outputs : tuple of Variable
        In value-reference order (the first parameter is ``h``).
    defines : dict of str to int
        ``#define`` lines of ``block_config.h``.
    tables : dict of str to list of int
        ``static const int`` arrays of ``block_config.h``.

    """

    kind: str
    description: str
    parameters: tuple[Variable, ...]
    inputs: tuple[Variable, ...] = ()
    outputs: tuple[Variable, ...] = ()
    defines: dict[str, int] = field(default_factory=dict)
    tables: dict[str, list[int]] = field(default_factory=dict)

    @property
    def variables(self) -> list[Variable]:
        """Every variable, in value-reference order."""
        return [*self.parameters, *self.inputs, *self.outputs]


def grid_parameter() -> Variable:
    """The parameter ``h`` every source FMU has first."""
    return Variable("h", "parameter", 0.0, "s", "step grid: after a step the time is "
                    "t0 + k h, the master's t_k (0: the importer's t + dt)")


def config_text(spec: SourceSpec) -> str:
    """What ``block_config.h`` carries for the source core: kind, sizes, tables."""
    lines = [
        "#define SRC_FUNCTIONS 1", "#define SRC_CONSTANT 2", "#define SRC_FORMATION 3",
        f"#define SRC_KIND {KIND_CODES[spec.kind]}", f"#define SRC_TIME_EPS {TIME_EPS!r}",
        *(f"#define {k} {v}" for k, v in spec.defines.items()),
    ]
    text = "\n".join(lines) + "\n"
    text += c_array("int", "SRC_INF_ALLOWED", [int(v.never) for v in spec.parameters])
    return text + "".join(c_array("int", k, v) for k, v in spec.tables.items())


def core_spec(spec: SourceSpec, *, identifier: str) -> CoreSpec:
    """The block core of ``spec`` (its variables, the source core, its tables)."""
    variables = [CoreVariable(v.name, "Real", i, v.causality, v.start, v.unit, v.description)
                 for i, v in enumerate(spec.variables)]
    dependencies = {v.name: (spec.inputs[v.depends].name,) if v.depends is not None else ()
                    for v in spec.outputs}
    h = spec.parameters[0].start or 0.0
    return CoreSpec(
        identifier=identifier, description=spec.description, variables=tuple(variables),
        core=CORE, headers=(TIMEFN[1],), support=(TIMEFN[0],), feedthrough=bool(spec.inputs),
        dependencies=dependencies, config=config_text(spec),
        step_size="h" if h > 0.0 else None, fixed=("h",))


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
            kinds.append(TERM_CODES[slot.kind])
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


def _functions_spec(layout: Sequence[Sequence[TermSlot]], block: str, *, names: Sequence[str],
                    units: Sequence[str | None], description: str, outputs: list[Variable],
                    inputs: Sequence[Variable] = (), add: bool = False,
                    targets: Sequence[int], rate_targets: Sequence[int] | None = None,
                    copy: Sequence[int] | None = None,
                    alias: Sequence[int] | None = None) -> SourceSpec:
    layouts = _check_layouts(layout, len(names), block)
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
    return _functions_spec(layout, "command", names=AXES, units=OUTPUT_UNITS,
                           description="Command generator: r(t), a sum of steps, ramps, "
                           "sines and waypoints per axis",
                           outputs=_elements("r", OUTPUT_UNITS, "output", "command r"),
                           targets=range(3))


def command_stream_spec(layout: Sequence[Sequence[TermSlot]]) -> SourceSpec:
    """The command stream: ``c[1..6]`` = [r, dr/dt] from the functions x, y, z."""
    return _functions_spec(layout, "command stream", names=AXES, units=OUTPUT_UNITS,
                           description="Command stream: [r(t), dr/dt(t)] for model-based "
                           "delay compensation",
                           outputs=_elements("c", COMMAND_STREAM_UNITS, "output",
                                             "[r, dr/dt]"),
                           targets=range(3), rate_targets=range(3, 6))


def input_disturbance_spec(layout: Sequence[Sequence[TermSlot]]) -> SourceSpec:
    """The input disturbance: ``u_out = u_in + d(t)``, functions u1..u4."""
    return _functions_spec(
        layout, "input disturbance", names=CHANNELS, units=INPUT_UNITS,
        description="Input disturbance: u_out = u_in + d(t) (direct feedthrough)",
        inputs=_elements("u_in", INPUT_UNITS, "input", "plant input from the controller"),
        outputs=_elements("u_out", INPUT_UNITS, "output", "disturbed plant input",
                          depends=range(4)),
        add=True, targets=range(4), copy=range(4))


def output_disturbance_spec(layout: Sequence[Sequence[TermSlot]]) -> SourceSpec:
    """The output disturbance: d(t) on x, y, z of the state; ``y_out`` the positions."""
    n = len(STATE_UNITS)
    outputs = _elements("x_out", STATE_UNITS, "output", "disturbed state",
                        depends=range(n))
    outputs += _elements("y_out", OUTPUT_UNITS, "output", "disturbed position",
                         depends=POSITION_INDEX)
    return _functions_spec(
        layout, "output disturbance", names=AXES, units=OUTPUT_UNITS,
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
