"""FMI 2.0 and 3.0 Co-Simulation FMUs of blocks with a C core.

A block kind with a C core (the channel, the motor mixer, the sources, the prediction
block, the measurement noise; see :mod:`cosim_formation.native.core`) implements
``native/block_core.h``; here
that core goes behind one generic FMI 2.0 interface (``c/block_fmi2.c``) and one FMI 3.0
interface (``c/block_fmi3.c``), both on the logging, checks and instances of
``c/shell_common.c`` (compiled for a discrete block by ``c/block_shell.c``). This module
writes what differs per FMU: the generated ``block_config.h`` (sizes, value-reference
layout, names, start values), the model description of either version and, for FMI 3.0,
``sources/buildDescription.xml``; it compiles, validates with fmpy and zips the FMU whole
or not at all. :func:`build_block_fmu_of` builds the FMU of a block of a diagram with the
block's own values as the FMU's defaults.

Value references: Reals (FMI 3.0 ``Float64``) from 0 in the order of the variables, laid
out parameters, then inputs, then outputs; Integers (``Int32``) from 0 in FMI 2.0 and from
the number of Reals in FMI 3.0 (whose references are one space); FMI 3.0's independent
variable ``time`` last.
"""

from __future__ import annotations

import math
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from cosim_formation.errors import ExportError
from cosim_formation.export.package import build_description_element, finish_fmu, new_sources
from cosim_formation.native.core import CoreSpec, Variable, config_text, token_of, with_starts

#: The C files beside this module.
C_DIR = Path(__file__).parent / "c"
#: What every discrete block's FMU carries besides its model core.
SHELL_FILES = ("block_shell.h", "block_shell.c", "shell_common.h", "shell_common.c",
               "shell_phases.h")
#: The FMI interface per version, and the header it shares with the ODE models' shell.
INTERFACES = {2: ("block_fmi2.c", "fmi2_common.h"), 3: ("block_fmi3.c", "fmi3_common.h")}
#: C files in ``sources/`` that are included, not compiled on their own.
INCLUDED_ONLY = ("shell_common.c",)


def check_fmi_version(fmi_version: object) -> int:
    """``fmi_version`` if it is 2 or 3, else ExportError naming the key."""
    if fmi_version not in INTERFACES:
        raise ExportError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    return int(fmi_version)


def _xml_number(value: float | int) -> str:
    """An xs:double or xs:int literal (infinities as ``INF`` / ``-INF``)."""
    if isinstance(value, float) and math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return repr(value)


def _serialize(root: ET.Element) -> bytes:
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def _default_experiment(root: ET.Element, spec: CoreSpec) -> None:
    attrs: dict[str, str] = {}
    if spec.step_size is not None:
        step = next(v.start for v in spec.variables if v.name == spec.step_size)
        attrs["stepSize"] = repr(step)
    attrs.update((name, repr(float(value))) for name, value in spec.experiment)
    if attrs:
        ET.SubElement(root, "DefaultExperiment", {"startTime": "0", **attrs})


def _variability(v: Variable) -> dict[str, str]:
    if v.causality == "parameter":
        return {"variability": "fixed", "initial": "exact"}
    if v.causality == "input":
        return {"variability": "discrete"}
    return {"variability": "discrete", "initial": "calculated"}


def _variable(v: Variable, reference: int) -> tuple[dict[str, str], dict[str, str]]:
    """A variable's own attributes, and those of its type (start, unit)."""
    attrs = {"name": v.name, "valueReference": str(reference), "description": v.description,
             "causality": v.causality, **_variability(v)}
    typed = {} if v.start is None else {"start": _xml_number(v.start)}
    if v.unit:
        typed["unit"] = v.unit
    return attrs, typed


def model_description2(spec: CoreSpec, *, token: str, sources: list[str]) -> bytes:
    """The FMI 2.0 ``modelDescription.xml`` of a block FMU."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": spec.identifier, "guid": token,
        "description": spec.description, "generationTool": "cosim-formation block FMU",
        "variableNamingConvention": spec.naming, "numberOfEventIndicators": "0"})
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": spec.identifier, "canHandleVariableCommunicationStepSize": "true",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true", "canGetAndSetFMUstate": "false",
        "canSerializeFMUstate": "false", "providesDirectionalDerivative": "false"})
    files = ET.SubElement(cs, "SourceFiles")
    for name in sources:
        ET.SubElement(files, "File", {"name": name})
    units = sorted({v.unit for v in spec.variables if v.unit})
    if units:
        definitions = ET.SubElement(root, "UnitDefinitions")
        for unit in units:
            ET.SubElement(definitions, "Unit", {"name": unit})
    _default_experiment(root, spec)
    variables = ET.SubElement(root, "ModelVariables")
    index = {v.name: i for i, v in enumerate(spec.variables, start=1)}
    for v in spec.variables:
        attrs, typed = _variable(v, v.reference)
        ET.SubElement(ET.SubElement(variables, "ScalarVariable", attrs), v.kind, typed)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for v in spec.variables:
        if v.causality == "output":
            deps = " ".join(str(index[n]) for n in spec.dependencies.get(v.name, ()))
            ET.SubElement(outputs, "Unknown", {"index": str(index[v.name]),
                                               "dependencies": deps})
            ET.SubElement(initial, "Unknown", {"index": str(index[v.name])})
    return _serialize(root)


def references3(spec: CoreSpec) -> dict[str, int]:
    """FMI 3.0 value reference of every variable, and of ``time``."""
    n_real = len(spec.reals)
    refs = {v.name: v.reference + (n_real if v.kind == "Integer" else 0)
            for v in spec.variables}
    refs["time"] = n_real + len(spec.integers)
    return refs


def model_description3(spec: CoreSpec, *, token: str) -> bytes:
    """The FMI 3.0 ``modelDescription.xml`` of a block FMU (Co-Simulation)."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": spec.identifier, "instantiationToken": token,
        "description": spec.description, "generationTool": "cosim-formation block FMU",
        "variableNamingConvention": spec.naming})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": spec.identifier, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": "false", "canSerializeFMUState": "false",
        "providesDirectionalDerivatives": "false", "providesAdjointDerivatives": "false"})
    definitions = ET.SubElement(root, "UnitDefinitions")
    for unit in sorted({"s", *[v.unit for v in spec.variables if v.unit]}):
        ET.SubElement(definitions, "Unit", {"name": unit})
    _default_experiment(root, spec)
    refs = references3(spec)
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", {
        "name": "time", "valueReference": str(refs["time"]), "causality": "independent",
        "variability": "continuous", "description": "Simulation time", "unit": "s"})
    for v in (*spec.reals, *spec.integers):
        attrs, typed = _variable(v, refs[v.name])
        ET.SubElement(variables, "Float64" if v.kind == "Real" else "Int32", {**attrs, **typed})
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in spec.reals if v.causality == "output"]
    for v in outputs:
        deps = " ".join(str(refs[n]) for n in spec.dependencies.get(v.name, ()))
        ET.SubElement(structure, "Output", {"valueReference": str(refs[v.name]),
                                            "dependencies": deps})
    for v in outputs:
        ET.SubElement(structure, "InitialUnknown", {"valueReference": str(refs[v.name])})
    return _serialize(root)


def build_block_fmu(spec: CoreSpec, target: Path | str, *, fmi_version: int = 2,
                    start: Mapping[str, float | int] | None = None,
                    identifier: str | None = None, what: str | None = None) -> Path:
    """Compile, describe, validate and zip the FMU of ``spec`` into ``target``.

    Parameters
    ----------
    spec : CoreSpec
        The core's variables (with their default starts), C files and dependencies.
    target : Path or str
        The ``.fmu`` to write; replaced only once the new one is whole and valid.
    fmi_version : {2, 3}
        FMI 2.0 or 3.0 Co-Simulation.
    start : mapping of str to float or int, optional
        Start values of parameters or inputs; the others keep those of ``spec``.
    identifier : str, optional
        Model identifier (the name of the binary); that of ``spec`` by default.
    what : str, optional
        Names the FMU in the messages about ``start``; the identifier by default.

    Returns
    -------
    Path
        ``target``.

    Raises
    ------
    ExportError
        A bad ``fmi_version``, an unknown name or a value that is not a number in
        ``start``, a compiler failure or an FMU fmpy finds invalid.

    """
    spec = with_starts(spec, start, what=what or spec.identifier)
    if identifier is not None and identifier != spec.identifier:
        spec = replace(spec, identifier=identifier)
    if not spec.identifier.isidentifier() or not spec.identifier.isascii():
        raise ExportError(f"block FMU: identifier {spec.identifier!r} is not a C identifier")
    version = check_fmi_version(fmi_version)
    shell = tuple(C_DIR / name for name in (*SHELL_FILES, *INTERFACES[version]))
    token = token_of(spec, version, files=shell)
    target = Path(target)
    files = [*spec.files, *shell]
    # the core, the C files beside it and the interface; a core's headers (which may be
    # C files it includes) are not compiled on their own
    compiled = [spec.core, *spec.support, *shell]
    c_files = sorted({p.name for p in compiled
                      if p.suffix == ".c" and p.name not in INCLUDED_ONLY})
    with tempfile.TemporaryDirectory(prefix="cosim-block-") as tmp:
        content = Path(tmp) / spec.identifier
        sources = new_sources(content, files=files, fmi_version=version)
        (sources / "block_config.h").write_text(config_text(spec, token))
        if version == 2:
            (content / "modelDescription.xml").write_bytes(
                model_description2(spec, token=token, sources=c_files))
        else:
            (content / "modelDescription.xml").write_bytes(model_description3(spec, token=token))
            (sources / "buildDescription.xml").write_bytes(
                _serialize(build_description_element(spec.identifier, sources=c_files)))
        label = f"{spec.identifier} (FMI {version}.0)"
        finish_fmu(content, target, identifier=spec.identifier, c_files=c_files,
                   fmi_version=version, model=label, what=f"FMU {label}")
    return target


def build_block_fmu_of(block: Any, target: Path | str, *, step: float, fmi_version: int = 2,
                       identifier: str | None = None) -> Path:
    """The FMU of a block with a C core, with the block's own values as its defaults.

    Parameters
    ----------
    block : Block
        A block whose kind has a core (:meth:`~cosim_formation.master.block.Block.
        core_form`).
    target : Path or str
        The ``.fmu`` to write.
    step : float
        The base step h, s.
    fmi_version : {2, 3}
        FMI 2.0 or 3.0 Co-Simulation.
    identifier : str, optional
        Model identifier; the core's by default.

    Raises
    ------
    ExportError
        A block without a core, or what :func:`build_block_fmu` raises.

    """
    form = block.core_form(step=step)
    if form is None:
        raise ExportError(f"block {block.name!r}: a {type(block).__name__} has no C core "
                          "to build an FMU of")
    return build_block_fmu(form.spec, target, fmi_version=fmi_version,
                           start=dict(form.parameters), identifier=identifier,
                           what=f"block {block.name!r}")
