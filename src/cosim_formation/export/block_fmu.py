"""FMI 2.0 and 3.0 Co-Simulation FMUs of discrete blocks with hand-written C model cores.

A discrete block (the channel, the motor mixer, the prediction block) is a C model core
that implements ``c/block_core.h`` behind one generic FMI 2.0 interface
(``c/block_fmi2.c``) and one FMI 3.0 interface (``c/block_fmi3.c``), both on the logging,
checks and instances of ``c/shell_common.c`` (compiled for a discrete block by
``c/block_shell.c``). This module writes what differs per FMU: the generated
``block_config.h`` (sizes, value-reference layout, names, start values), the model
description of either version and, for FMI 3.0, ``sources/buildDescription.xml``; it
compiles, validates with fmpy and zips the FMU whole or not at all.

Value references: Reals (FMI 3.0 ``Float64``) from 0 in the order of the variables, laid
out parameters, then inputs, then outputs; Integers (``Int32``) from 0 in FMI 2.0 and from
the number of Reals in FMI 3.0 (whose references are one space); FMI 3.0's independent
variable ``time`` last.
"""

from __future__ import annotations

import hashlib
import math
import shutil
import tempfile
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from cosim_formation.errors import ExportError
from cosim_formation.export.package import compile_binary, write_fmu_atomically
from cosim_formation.fmu.platform import (
    FMI2_HEADERS,
    FMI3_HEADERS,
    fmi2_platform,
    fmi3_platform,
    fmi_header_dir,
    shared_library_suffix,
)
from cosim_formation.fmu.validation import validation_problems

#: The C files beside this module.
C_DIR = Path(__file__).parent / "c"
#: What every discrete block's FMU carries besides its model core.
SHELL_FILES = ("block_core.h", "block_shell.h", "block_shell.c", "shell_common.h",
               "shell_common.c")
#: The FMI interface per version.
INTERFACES = {2: "block_fmi2.c", 3: "block_fmi3.c"}
#: C files in ``sources/`` that are included, not compiled on their own.
INCLUDED_ONLY = ("shell_common.c",)


@dataclass(frozen=True)
class Variable:
    """One scalar variable of a block FMU.

    Attributes
    ----------
    name : str
        Structured name, e.g. ``U[1]``.
    kind : {"Real", "Integer"}
        FMI 2.0 type (FMI 3.0: ``Float64``, ``Int32``).
    reference : int
        Value reference within its kind (see the module docstring for FMI 3.0).
    causality : {"parameter", "input", "output"}
    start : float or int or None
        Start value (None for outputs).
    unit : str or None
    description : str

    """

    name: str
    kind: str
    reference: int
    causality: str
    start: float | int | None
    unit: str | None = None
    description: str = ""


@dataclass(frozen=True)
class BlockSpec:
    """What one discrete block's FMU is made of.

    Attributes
    ----------
    identifier : str
        Model identifier (name of the binary).
    description : str
        The model description's ``description``.
    variables : tuple of Variable
        Reals in reference order (parameters, inputs, outputs), then Integers.
    core_files : tuple of str
        The model core's files in :data:`C_DIR` (``.c`` ones are compiled).
    feedthrough : bool
        Outputs depend on the inputs of the same instant.
    dependencies : mapping of str to tuple of str
        Output name -> the inputs it depends on directly (empty: none).
    config : str
        Block-specific C text appended to ``block_config.h``.
    extra_headers : mapping of str to str
        Further generated files in ``sources/`` (name -> text).
    step_size : str or None
        The name of the parameter whose start value is the ``DefaultExperiment``'s step.

    """

    identifier: str
    description: str
    variables: tuple[Variable, ...]
    core_files: tuple[str, ...]
    feedthrough: bool
    dependencies: Mapping[str, tuple[str, ...]]
    config: str = ""
    extra_headers: Mapping[str, str] = field(default_factory=dict)
    step_size: str | None = None

    @property
    def reals(self) -> list[Variable]:
        """The Real variables, in reference order."""
        return [v for v in self.variables if v.kind == "Real"]

    @property
    def integers(self) -> list[Variable]:
        """The Integer variables, in reference order."""
        return [v for v in self.variables if v.kind == "Integer"]

    def first(self, causality: str) -> int:
        """Reference of the first Real of ``causality`` (the next one's if none)."""
        order = ("parameter", "input", "output")
        before = order[: order.index(causality)]
        return sum(1 for v in self.reals if v.causality in before)


def check_fmi_version(fmi_version: object) -> int:
    """``fmi_version`` if it is 2 or 3, else ExportError naming the key."""
    if fmi_version not in INTERFACES:
        raise ExportError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    return int(fmi_version)


def with_starts(spec: BlockSpec, start: Mapping[str, float | int] | None, *, what: str
                ) -> BlockSpec:
    """``spec`` with the given parameter or input start values.

    Raises
    ------
    ExportError
        A name that is no parameter or input of the FMU, or a value that is not a number.

    """
    if not start:
        return spec
    settable = {v.name: v for v in spec.variables if v.causality != "output"}
    unknown = sorted(set(start) - set(settable))
    if unknown:
        raise ExportError(f"{what}: no parameter or input named {unknown[:5]}")
    out = []
    for v in spec.variables:
        if v.name in start:
            value = start[v.name]
            try:
                v = replace(v, start=int(value) if v.kind == "Integer" else float(value))
            except (TypeError, ValueError) as error:
                raise ExportError(f"{what}: start value of {v.name!r} must be a number, "
                                  f"got {value!r}") from error
        out.append(v)
    return replace(spec, variables=tuple(out))


def _c_double(x: float) -> str:
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    if math.isnan(x):
        return "NAN"
    return repr(float(x))


def _c_array(ctype: str, name: str, items: Sequence[object]) -> str:
    body = ", ".join(str(x) for x in items) if items else "0"
    return f"static const {ctype} {name}[{max(1, len(items))}] = {{{body}}};\n"


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def config_header(spec: BlockSpec, token: str) -> str:
    """The generated ``block_config.h``: token, sizes, layout, names, start values."""
    reals = spec.reals
    lines = [
        f"/* Generated by cosim_formation.export.block_fmu: {spec.identifier}. */",
        "#ifndef COSIM_BLOCK_CONFIG_H", "#define COSIM_BLOCK_CONFIG_H", "#include <math.h>",
        f"#define BLOCK_TOKEN {_c_string(token)}",
        f"#define BLOCK_N_REAL {len(reals)}", f"#define BLOCK_N_INTEGER {len(spec.integers)}",
        f"#define BLOCK_VR_INPUT {spec.first('input')}",
        f"#define BLOCK_VR_OUTPUT {spec.first('output')}",
        f"#define BLOCK_FEEDTHROUGH {int(spec.feedthrough)}", "",
    ]
    text = "\n".join(lines)
    text += _c_array("char *const", "BLOCK_REAL_NAMES", [_c_string(v.name) for v in reals])
    text += _c_array("double", "BLOCK_REAL_START",
                     [_c_double(float(v.start or 0.0)) for v in reals])
    return text + spec.config + "\n#endif\n"


def token_of(spec: BlockSpec, fmi_version: int) -> str:
    """GUID / instantiation token: changes with the variables, the C sources, the version."""
    digest = hashlib.sha256(repr((fmi_version, spec.identifier, spec.variables,
                                  sorted(spec.dependencies.items()), spec.config,
                                  sorted(spec.extra_headers.items()))).encode())
    for name in (*SHELL_FILES, INTERFACES[fmi_version], *spec.core_files):
        digest.update((C_DIR / name).read_bytes())
    return "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"


def _xml_number(value: float | int) -> str:
    """An xs:double or xs:int literal (infinities as ``INF`` / ``-INF``)."""
    if isinstance(value, float) and math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return repr(value)


def _serialize(root: ET.Element) -> bytes:
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def _default_experiment(root: ET.Element, spec: BlockSpec) -> None:
    if spec.step_size is None:
        return
    step = next(v.start for v in spec.variables if v.name == spec.step_size)
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stepSize": repr(step)})


def _variability(v: Variable) -> dict[str, str]:
    if v.causality == "parameter":
        return {"variability": "fixed", "initial": "exact"}
    if v.causality == "input":
        return {"variability": "discrete"}
    return {"variability": "discrete", "initial": "calculated"}


def model_description2(spec: BlockSpec, *, token: str, sources: list[str]) -> bytes:
    """The FMI 2.0 ``modelDescription.xml`` of a block FMU."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": spec.identifier, "guid": token,
        "description": spec.description, "generationTool": "cosim-formation block FMU",
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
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
        element = ET.SubElement(variables, "ScalarVariable", {
            "name": v.name, "valueReference": str(v.reference), "description": v.description,
            "causality": v.causality, **_variability(v)})
        typed: dict[str, str] = {}
        if v.start is not None:
            typed["start"] = _xml_number(v.start)
        if v.unit:
            typed["unit"] = v.unit
        ET.SubElement(element, v.kind, typed)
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


def references3(spec: BlockSpec) -> dict[str, int]:
    """FMI 3.0 value reference of every variable, and of ``time``."""
    n_real = len(spec.reals)
    refs = {v.name: v.reference + (n_real if v.kind == "Integer" else 0)
            for v in spec.variables}
    refs["time"] = n_real + len(spec.integers)
    return refs


def model_description3(spec: BlockSpec, *, token: str) -> bytes:
    """The FMI 3.0 ``modelDescription.xml`` of a block FMU (Co-Simulation)."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": spec.identifier, "instantiationToken": token,
        "description": spec.description, "generationTool": "cosim-formation block FMU",
        "variableNamingConvention": "structured"})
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
        attrs = {"name": v.name, "valueReference": str(refs[v.name]),
                 "description": v.description, "causality": v.causality, **_variability(v)}
        if v.start is not None:
            attrs["start"] = _xml_number(v.start)
        if v.unit:
            attrs["unit"] = v.unit
        ET.SubElement(variables, "Float64" if v.kind == "Real" else "Int32", attrs)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in spec.reals if v.causality == "output"]
    for v in outputs:
        deps = " ".join(str(refs[n]) for n in spec.dependencies.get(v.name, ()))
        ET.SubElement(structure, "Output", {"valueReference": str(refs[v.name]),
                                            "dependencies": deps})
    for v in outputs:
        ET.SubElement(structure, "InitialUnknown", {"valueReference": str(refs[v.name])})
    return _serialize(root)


def build_description3(spec: BlockSpec, *, sources: list[str]) -> bytes:
    """``sources/buildDescription.xml`` of an FMI 3.0 block FMU: the C files, C99."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": spec.identifier})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in sources:
        ET.SubElement(files, "SourceFile", {"name": name})
    return _serialize(root)


def build_block_fmu(spec: BlockSpec, target: Path, *, fmi_version: int = 2) -> Path:
    """Compile, describe, validate and zip the FMU of ``spec`` into ``target``.

    Parameters
    ----------
    spec : BlockSpec
        The block's variables, C core and dependencies.
    target : Path
        The ``.fmu`` to write; replaced only once the new one is whole and valid.
    fmi_version : {2, 3}
        FMI 2.0 or 3.0 Co-Simulation.

    Returns
    -------
    Path
        ``target``.

    Raises
    ------
    ExportError
        A bad ``fmi_version``, a compiler failure or an FMU fmpy finds invalid.

    """
    version = check_fmi_version(fmi_version)
    token = token_of(spec, version)
    target = Path(target)
    interface = INTERFACES[version]
    files = (*SHELL_FILES, interface, *spec.core_files)
    c_files = sorted(n for n in files if n.endswith(".c") and n not in INCLUDED_ONLY)
    with tempfile.TemporaryDirectory(prefix="cosim-block-") as tmp:
        content = Path(tmp) / spec.identifier
        sources = content / "sources"
        sources.mkdir(parents=True)
        for name in files:
            shutil.copyfile(C_DIR / name, sources / name)
        for name in (FMI2_HEADERS if version == 2 else FMI3_HEADERS):
            shutil.copyfile(fmi_header_dir() / name, sources / name)
        (sources / "block_config.h").write_text(config_header(spec, token))
        for name, text in spec.extra_headers.items():
            (sources / name).write_text(text)
        if version == 2:
            (content / "modelDescription.xml").write_bytes(
                model_description2(spec, token=token, sources=c_files))
            platform = fmi2_platform()
        else:
            (content / "modelDescription.xml").write_bytes(model_description3(spec, token=token))
            (sources / "buildDescription.xml").write_bytes(
                build_description3(spec, sources=c_files))
            platform = fmi3_platform()
        binary = content / "binaries" / platform / (spec.identifier + shared_library_suffix())
        compile_binary(sources, c_files, binary, model=f"{spec.identifier} (FMI {version}.0)")
        problems = validation_problems(content)
        if problems:
            raise ExportError(f"FMU {spec.identifier} (FMI {version}.0) fails fmpy's "
                              "validation:\n  " + "\n  ".join(problems))
        write_fmu_atomically(content, target)
    return target
