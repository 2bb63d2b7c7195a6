"""The source-like blocks of the diagram as FMI 2.0 / 3.0 Co-Simulation FMUs.

The command generator, the command stream ``[r, dr/dt]``, a constant, the formation
geometry with its switches, and the input and output disturbances, each as an FMU whose
parameters are a scenario's values (see docs/block-fmus.md, "Sources"). The build fixes
only sizes: the layout of each time function (:mod:`cosim_formation.export.source_layout`),
the followers and rows of a formation, the size of a constant. The FMUs are one
hand-written C core (``c/source_core.c``, ``c/timefn_core.c``) behind the discrete
blocks' FMI interfaces (:mod:`cosim_formation.export.block_fmu`); their outputs are the
Python blocks' outputs at the same times, bit for bit.

The ``*_parameters`` functions map a scenario's values to the FMU's start values: from
the schema tables (:mod:`cosim_formation.scenario.schema`, read by their fields, so that
this package does not import the scenario package), or from time functions
(:func:`functions_parameters`) and schedules (:func:`schedule_parameters`);
:mod:`cosim_formation.export.source_blocks` does it for a built block.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from cosim_formation.export.source_build import SourceSpec, build_source_fmu, with_starts
from cosim_formation.export.source_layout import (
    FunctionLayout,
    TermSlot,
    function_layout,
    merge_layouts,
)
from cosim_formation.export.source_parameters import (
    ScenarioSources,
    command_functions,
    command_layout,
    command_parameters,
    command_stream_parameters,
    constant_parameters,
    disturbance_functions,
    disturbance_layout,
    formation_parameters,
    formation_rows,
    functions_parameters,
    input_disturbance_parameters,
    output_disturbance_parameters,
    scenario_sources,
    schedule_parameters,
)
from cosim_formation.export.source_specs import (
    AXES,
    CHANNELS,
    command_spec,
    command_stream_spec,
    constant_spec,
    formation_spec,
    input_disturbance_spec,
    output_disturbance_spec,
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
