"""Build a source FMU from its spec, as a discrete block FMU (:mod:`.block_fmu`).

A :class:`SourceSpec` lists the FMU's parameters, inputs and outputs and the tables the
C core (``c/source_core.c``, on ``c/block_core.h``, with the time functions of
``c/timefn_core.c``) reads; :func:`build_source_fmu` turns it into a
:class:`~cosim_formation.export.block_fmu.BlockSpec` whose generated ``block_config.h``
carries those tables, and builds it behind the discrete blocks' FMI 2.0 or 3.0 interface.

Value references: the Reals from 0, the parameters (``h`` first), the inputs, the
outputs; FMI 3.0 adds ``time`` one past the last.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from cosim_formation.blocks.timefunctions import TIME_EPS
from cosim_formation.errors import ExportError
from cosim_formation.export import block_fmu

#: The model core's C files (in ``export/c/``).
CORE_FILES = ("source_core.c", "timefn_core.c", "timefn_core.h")
#: ``SRC_KIND`` of ``source_core.c``.
KIND_CODES = {"functions": 1, "constant": 2, "formation": 3}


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

    def reference(self, name: str) -> int:
        """The value reference of variable ``name``."""
        return next(i for i, v in enumerate(self.variables) if v.name == name)


def grid_parameter() -> Variable:
    """The parameter ``h`` every source FMU has first."""
    return Variable("h", "parameter", 0.0, "s", "step grid: after a step the time is "
                    "t0 + k h, the master's t_k (0: the importer's t + dt)")


def with_starts(spec: SourceSpec, start: Mapping[str, float]) -> SourceSpec:
    """``spec`` with the start values of ``start`` (parameters and inputs).

    Raises
    ------
    ExportError
        A name that is no parameter or input of the FMU.

    """
    known = {v.name for v in (*spec.parameters, *spec.inputs)}
    unknown = sorted(set(start) - known)
    if unknown:
        raise ExportError(f"source FMU: no parameter or input named {unknown[:5]}")

    def set_start(v: Variable) -> Variable:
        return replace(v, start=float(start[v.name])) if v.name in start else v

    return replace(spec, parameters=tuple(map(set_start, spec.parameters)),
                   inputs=tuple(map(set_start, spec.inputs)))


# --- the discrete block ---------------------------------------------------------------
def _array(ctype: str, name: str, items: Sequence[object]) -> str:
    body = ", ".join(str(x) for x in items) if items else "0"
    return f"static const {ctype} {name}[{max(1, len(items))}] = {{{body}}};"


def config_text(spec: SourceSpec) -> str:
    """What ``block_config.h`` carries for the source core: kind, sizes, tables."""
    lines = [
        "#define SRC_FUNCTIONS 1", "#define SRC_CONSTANT 2", "#define SRC_FORMATION 3",
        f"#define SRC_KIND {KIND_CODES[spec.kind]}", f"#define SRC_TIME_EPS {TIME_EPS!r}",
        *(f"#define {k} {v}" for k, v in spec.defines.items()),
        _array("int", "SRC_INF_ALLOWED", [int(v.never) for v in spec.parameters]),
        *(_array("int", k, v) for k, v in spec.tables.items()),
    ]
    return "\n".join(lines) + "\n"


def block_spec(spec: SourceSpec, *, identifier: str) -> block_fmu.BlockSpec:
    """The discrete block FMU of ``spec``."""
    variables = [block_fmu.Variable(v.name, "Real", i, v.causality, v.start, v.unit,
                                    v.description)
                 for i, v in enumerate(spec.variables)]
    dependencies = {v.name: (spec.inputs[v.depends].name,) if v.depends is not None else ()
                    for v in spec.outputs}
    h = spec.parameters[0].start or 0.0
    return block_fmu.BlockSpec(
        identifier=identifier, description=spec.description, variables=tuple(variables),
        core_files=CORE_FILES, feedthrough=bool(spec.inputs), dependencies=dependencies,
        config=config_text(spec), step_size="h" if h > 0.0 else None)


def build_source_fmu(spec: SourceSpec, target: Path, *, fmi_version: int,
                     identifier: str) -> Path:
    """Build the FMU of ``spec`` into ``target`` (a ``.fmu`` file); return ``target``.

    Raises
    ------
    ExportError
        An FMI version other than 2 or 3, a bad identifier, a compiler failure or an FMU
        that fails fmpy's validation.

    """
    block_fmu.check_fmi_version(fmi_version)
    if not identifier.isidentifier() or not identifier.isascii():
        raise ExportError(f"source FMU: identifier {identifier!r} is not a C identifier")
    return block_fmu.build_block_fmu(block_spec(spec, identifier=identifier), Path(target),
                                     fmi_version=fmi_version)
