"""The source FMU of one of our Python source blocks, with the block's values as parameters.

For a block of a built diagram (a scenario's ``Flight.blocks``): the command generator,
the command stream, a constant, the formation geometry, an input or output disturbance.
:func:`block_parameters` gives the start values that make an FMU of that kind the block;
:func:`build_block_fmu` builds the FMU of the block's exact sizes with them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from cosim_formation.blocks import (
    CommandGenerator,
    CommandStream,
    Constant,
    FormationGeometry,
    InputDisturbance,
    OutputDisturbance,
)
from cosim_formation.errors import ExportError
from cosim_formation.export import source_fmus as sf
from cosim_formation.export.source_layout import TermSlot, function_layout

#: block class -> (the FMU's function names, the block's functions' attribute, builder)
_FUNCTION_BLOCKS: dict[type, tuple[tuple[str, ...], str, Callable[..., Path]]] = {
    CommandGenerator: (sf.AXES, "axes", sf.build_command_fmu),
    CommandStream: (sf.AXES, "axes", sf.build_command_stream_fmu),
    InputDisturbance: (sf.CHANNELS, "channels", sf.build_input_disturbance_fmu),
    OutputDisturbance: (sf.AXES, "axes", sf.build_output_disturbance_fmu),
}
SOURCE_BLOCKS = (*_FUNCTION_BLOCKS, FormationGeometry, Constant)
#: The blocks that have a source FMU.
SourceBlock = (CommandGenerator | CommandStream | InputDisturbance | OutputDisturbance
               | FormationGeometry | Constant)


def _kind(block: SourceBlock) -> type:
    kind = type(block)
    if kind not in SOURCE_BLOCKS:
        raise ExportError(f"block {block.name!r}: a {kind.__name__} has no source FMU "
                          f"(those of {[k.__name__ for k in SOURCE_BLOCKS]} have)")
    return kind


def schedule_of(block: FormationGeometry) -> list[tuple[float, dict[str, list[float]]]]:
    """The formation block's schedule with every follower's separation in every row."""
    return [(t, {f: block.table[r, i].tolist() for i, f in enumerate(block.followers)})
            for r, t in enumerate(block.times)]


def block_parameters(block: SourceBlock, *, step: float,
                     layout: Sequence[Sequence[TermSlot]] | None = None,
                     rows: int | None = None) -> dict[str, float]:
    """Start values that make the FMU of the block's kind this block.

    Parameters
    ----------
    block : SourceBlock
        A command generator, command stream, constant, formation geometry, input or
        output disturbance.
    step : float
        The base step h, s (the FMU's ``h``; a constant has none).
    layout : sequence of FunctionLayout, optional
        The FMU's layouts (blocks of time functions; default: the block's own).
    rows : int, optional
        The formation FMU's rows (default: the block's).

    Raises
    ------
    ExportError
        Another kind of block, or values the FMU cannot carry (naming the block).

    """
    kind = _kind(block)
    if isinstance(block, Constant):
        return {"h": float(step), **sf.constant_parameters(block.value.tolist())}
    if isinstance(block, FormationGeometry):
        return sf.schedule_parameters(schedule_of(block), block.followers, step=step,
                                      rows=rows, where=f"block {block.name!r}")
    names, attribute, _ = _FUNCTION_BLOCKS[kind]
    functions = getattr(block, attribute)
    where = [f"block {block.name!r}, {name}" for name in names]
    return {"h": float(step), **sf.functions_parameters(functions, names=names, layout=layout,
                                                        where=where)}


def build_block_fmu(block: SourceBlock, path: Path | str, *, step: float, fmi_version: int = 2,
                    identifier: str | None = None) -> Path:
    """Build the FMU of ``block``'s exact sizes, its values as start values.

    Parameters
    ----------
    block : SourceBlock
        A source block (see :func:`block_parameters`).
    path : Path or str
        The ``.fmu`` to write.
    step : float
        The base step h, s.
    fmi_version : {2, 3}
        FMI 2.0 or 3.0 Co-Simulation.
    identifier : str, optional
        The model identifier (default: the builder's, e.g. ``CommandGenerator``).

    Returns
    -------
    Path
        ``path``.

    """
    kind = _kind(block)
    start = block_parameters(block, step=step)
    options: dict[str, Any] = {"fmi_version": fmi_version, "start": start}
    if identifier is not None:
        options["identifier"] = identifier
    if isinstance(block, Constant):
        return sf.build_constant_fmu(block.value.size, path, unit=block.outputs["y"].unit,
                                     **options)
    if isinstance(block, FormationGeometry):
        return sf.build_formation_fmu(block.followers, len(block.times), path, **options)
    _, attribute, build = _FUNCTION_BLOCKS[kind]
    layout = [function_layout(f) for f in getattr(block, attribute)]
    return build(layout, path, **options)
