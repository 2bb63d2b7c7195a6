"""Build a source FMU from its spec: ``model_defs.h``, the model descriptions, the binary.

A :class:`SourceSpec` lists the FMU's parameters, inputs and outputs and the tables the
C core (``c/source_core.c``) reads; :func:`build_source_fmu` writes the generated
``model_defs.h`` beside the core, the time functions (``c/timefn_core.c``) and the generic
FMI shell of the version asked for, compiles them, checks the FMU with fmpy's validation
and zips it whole or not at all.

Value references: the parameters from 0 (``h`` first), the local ``t0``, the inputs, the
outputs; FMI 3.0 adds ``time`` one past the last.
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

from cosim_formation.blocks.timefunctions import TIME_EPS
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

C_DIR = Path(__file__).parent / "c"
#: The C files of every source FMU besides the shell of its FMI version.
C_FILES = ("source_core.c", "timefn_core.c", "timefn_core.h", "shell_common.c",
           "shell_common.h", "model_core.h", "dopri5.h")
SHELLS = {2: "fmi2_shell.c", 3: "fmi3_shell.c"}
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
    causality: str            # "parameter", "local", "input" or "output"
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
        ``#define`` lines of ``model_defs.h``.
    tables : dict of str to list of int
        ``static const int`` arrays of ``model_defs.h``.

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
        t0 = Variable("t0", "local", None, "s", "start time of the run: the origin of the "
                      "step grid t0 + k h")
        return [*self.parameters, t0, *self.inputs, *self.outputs]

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


# --- model_defs.h ---------------------------------------------------------------------
def _c_double(x: float) -> str:
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    if math.isnan(x):
        return "NAN"
    return repr(float(x))


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _array(ctype: str, name: str, items: Sequence[object]) -> str:
    body = ", ".join(str(x) for x in items) if items else "0"
    return f"static const {ctype} {name}[{max(1, len(items))}] = {{{body}}};"


def defs_header(spec: SourceSpec, guid: str) -> str:
    """The generated ``model_defs.h`` of ``spec``."""
    names = spec.variables
    np_, nu, ny = len(spec.parameters), len(spec.inputs), len(spec.outputs)
    lines = [
        "/* Generated by cosim_formation.export.source_build: a source FMU's layout. */",
        "#ifndef COSIM_MODEL_DEFS_H", "#define COSIM_MODEL_DEFS_H", "#include <math.h>",
        f"#define MODEL_GUID {_c_string(guid)}",
        "#define SRC_FUNCTIONS 1", "#define SRC_CONSTANT 2", "#define SRC_FORMATION 3",
        f"#define SRC_KIND {KIND_CODES[spec.kind]}", f"#define SRC_TIME_EPS {TIME_EPS!r}",
        # NU only sizes model_core.h's Jacobian array: at least 1 (C has no empty arrays)
        f"#define SRC_N_INPUTS {nu}", f"#define NU {max(nu, 1)}",
        "#define NX 0", f"#define NP {np_}", f"#define NYA {ny}",
        "#define VR_X 0", "#define VR_DX 0", "#define VR_P 0", "#define VR_H 0",
        f"#define VR_T0 {np_}", f"#define VR_U {np_ + 1}", f"#define VR_YA {np_ + 1 + nu}",
        f"#define NV {len(names)}",
        *(f"#define {k} {v}" for k, v in spec.defines.items()),
        _array("char *const", "MODEL_VARIABLE_NAMES", [_c_string(v.name) for v in names]),
        _array("double", "MODEL_START_VALUES",
               [_c_double(0.0 if v.start is None else v.start) for v in names]),
        _array("double", "MODEL_STATE_NOMINALS", [1.0]),
        _array("int", "SRC_INF_ALLOWED", [int(v.never) for v in names]),
        _array("int", "SRC_DEPENDS",
               [-1 if v.depends is None else v.depends for v in spec.outputs]),
        *(_array("int", k, v) for k, v in spec.tables.items()),
        "#endif", "",
    ]
    return "\n".join(lines)


# --- model descriptions ---------------------------------------------------------------
def _xml_number(x: float) -> str:
    if math.isinf(x):
        return "INF" if x > 0 else "-INF"
    return repr(float(x))


def _serialize(root: ET.Element) -> bytes:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def _units(root: ET.Element, spec: SourceSpec, *, extra: Sequence[str] = ()) -> None:
    units = sorted({*extra, *(v.unit for v in spec.variables if v.unit)})
    definitions = ET.SubElement(root, "UnitDefinitions")
    for unit in units:
        ET.SubElement(definitions, "Unit", {"name": unit})


def _experiment(root: ET.Element, spec: SourceSpec) -> None:
    h = spec.parameters[0].start or 0.0
    attrs = {"startTime": "0"}
    if h > 0.0:
        attrs["stepSize"] = repr(h)
    ET.SubElement(root, "DefaultExperiment", attrs)


def _attributes(v: Variable) -> dict[str, str]:
    attrs = {"name": v.name, "description": v.description, "causality": v.causality}
    if v.causality == "parameter":
        attrs.update(variability="fixed", initial="exact")
    elif v.causality == "local":
        attrs.update(variability="fixed", initial="calculated")
    elif v.causality == "input":
        attrs["variability"] = "continuous"
    else:
        attrs.update(variability="continuous", initial="calculated")
    return attrs


def _typed(v: Variable) -> dict[str, str]:
    typed: dict[str, str] = {}
    if v.causality in ("parameter", "input"):
        typed["start"] = _xml_number(0.0 if v.start is None else v.start)
    if v.unit:
        typed["unit"] = v.unit
    return typed


def description2(spec: SourceSpec, *, guid: str, identifier: str,
                 sources: list[str]) -> bytes:
    """The FMI 2.0 ``modelDescription.xml``."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": identifier, "guid": guid,
        "description": spec.description, "generationTool": "cosim-formation source FMU",
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "canHandleVariableCommunicationStepSize": "true",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true", "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true", "providesDirectionalDerivative": "false"})
    files = ET.SubElement(cs, "SourceFiles")
    for name in sources:
        ET.SubElement(files, "File", {"name": name})
    _units(root, spec)
    _experiment(root, spec)
    variables = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(spec.variables):
        element = ET.SubElement(variables, "ScalarVariable",
                                {**_attributes(v), "valueReference": str(vr)})
        ET.SubElement(element, "Real", _typed(v))
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    first_input = len(spec.parameters) + 2      # 1-based index in ModelVariables
    first_output = first_input + len(spec.inputs)
    for i, v in enumerate(spec.outputs):
        deps = "" if v.depends is None else str(first_input + v.depends)
        ET.SubElement(outputs, "Unknown", {"index": str(first_output + i),
                                           "dependencies": deps})
        ET.SubElement(initial, "Unknown", {"index": str(first_output + i)})
    return _serialize(root)


def description3(spec: SourceSpec, *, token: str, identifier: str) -> bytes:
    """The FMI 3.0 ``modelDescription.xml``."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": identifier, "instantiationToken": token,
        "description": spec.description, "generationTool": "cosim-formation source FMU",
        "variableNamingConvention": "structured"})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false", "providesAdjointDerivatives": "false"})
    _units(root, spec, extra=("s",))
    _experiment(root, spec)
    variables = ET.SubElement(root, "ModelVariables")
    names = spec.variables
    ET.SubElement(variables, "Float64", {"name": "time", "valueReference": str(len(names)),
                                         "description": "Simulation time",
                                         "causality": "independent",
                                         "variability": "continuous", "unit": "s"})
    for vr, v in enumerate(names):
        ET.SubElement(variables, "Float64",
                      {**_attributes(v), "valueReference": str(vr), **_typed(v)})
    structure = ET.SubElement(root, "ModelStructure")
    first_input = len(spec.parameters) + 1      # value reference
    first_output = first_input + len(spec.inputs)
    for i, v in enumerate(spec.outputs):
        deps = "" if v.depends is None else str(first_input + v.depends)
        ET.SubElement(structure, "Output", {"valueReference": str(first_output + i),
                                            "dependencies": deps})
    for i in range(len(spec.outputs)):
        ET.SubElement(structure, "InitialUnknown", {"valueReference": str(first_output + i)})
    return _serialize(root)


def build_description(identifier: str, sources: list[str]) -> bytes:
    """The FMI 3.0 ``sources/buildDescription.xml``."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": identifier})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in sources:
        ET.SubElement(files, "SourceFile", {"name": name})
    return _serialize(root)


def source_guid(spec: SourceSpec, fmi_version: int) -> str:
    """A GUID that changes with the spec, the start values, the FMI version and the C."""
    digest = hashlib.sha256(repr((fmi_version, spec)).encode())
    for name in (*C_FILES, SHELLS[fmi_version]):
        digest.update((C_DIR / name).read_bytes())
    return "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"


# --- the build ------------------------------------------------------------------------
def build_source_fmu(spec: SourceSpec, target: Path, *, fmi_version: int,
                     identifier: str) -> Path:
    """Build the FMU of ``spec`` into ``target`` (a ``.fmu`` file); return ``target``.

    Raises
    ------
    ExportError
        An FMI version other than 2 or 3, a bad identifier, a compiler failure or an FMU
        that fails fmpy's validation.

    """
    if fmi_version not in SHELLS:
        raise ExportError(f"source FMU: fmi_version must be 2 or 3, got {fmi_version!r}")
    if not identifier.isidentifier() or not identifier.isascii():
        raise ExportError(f"source FMU: identifier {identifier!r} is not a C identifier")
    guid = source_guid(spec, fmi_version)
    target = Path(target)
    with tempfile.TemporaryDirectory(prefix="cosim-source-") as tmp:
        content = Path(tmp) / identifier
        sources = content / "sources"
        sources.mkdir(parents=True)
        shell = SHELLS[fmi_version]
        for name in (shell, *C_FILES):
            shutil.copyfile(C_DIR / name, sources / name)
        for name in FMI2_HEADERS if fmi_version == 2 else FMI3_HEADERS:
            shutil.copyfile(fmi_header_dir() / name, sources / name)
        (sources / "model_defs.h").write_text(defs_header(spec, guid), encoding="utf-8")
        c_files = sorted(n for n in (shell, *C_FILES) if n.endswith(".c"))
        if fmi_version == 2:
            xml = description2(spec, guid=guid, identifier=identifier, sources=c_files)
            platform = fmi2_platform()
        else:
            xml = description3(spec, token=guid, identifier=identifier)
            (sources / "buildDescription.xml").write_bytes(build_description(identifier,
                                                                             c_files))
            platform = fmi3_platform()
        (content / "modelDescription.xml").write_bytes(xml)
        binary = content / "binaries" / platform / (identifier + shared_library_suffix())
        compile_binary(sources, c_files, binary, model=f"source FMU {identifier}")
        problems = validation_problems(content)
        if problems:
            raise ExportError(f"source FMU {identifier} fails fmpy's validation:\n  "
                              + "\n  ".join(problems))
        write_fmu_atomically(content, target)
    return target
