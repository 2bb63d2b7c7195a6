"""The source blocks' cores with a block's values: their :class:`CoreForm` s.

One function per kind of configuration of ``source_core.c``: sums of time functions
(the command generator, the command stream, the disturbances), a formation schedule, a
constant. Each configures the core exactly for the block (the exact layout of each of its
time functions, its rows) and gives the block's values, with the master's base step as
the core's time grid ``h``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from cosim_formation.blocks.sources.layout import FunctionLayout, function_layout
from cosim_formation.blocks.sources.parameters import (
    constant_parameters,
    functions_parameters,
    grid,
    schedule_parameters,
)
from cosim_formation.blocks.sources.spec import (
    SourceSpec,
    constant_spec,
    core_spec,
    formation_spec,
)
from cosim_formation.blocks.sources.timefunctions import TimeFunction
from cosim_formation.master.forms import CoreForm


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
