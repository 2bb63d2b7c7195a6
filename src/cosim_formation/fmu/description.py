"""Read an FMU's model description and answer questions about its variables.

Also the checks that tell, before anything is loaded, why an FMU cannot run here: FMI 1.0,
no interface of a supported kind (Co-Simulation or Model Exchange; Scheduled Execution is
not supported), or no binary for this platform.
"""

from __future__ import annotations

import os
import re
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ModelVariable

from cosim_formation.errors import FMUError

#: the type names of a 64-bit real in FMI 2.0 and FMI 3.0
REAL_TYPES = frozenset({"Real", "Float64"})

#: the port dtype of each FMI type (FMI 2.0 Integer and Enumeration are 32-bit,
#: an FMI 3.0 Enumeration is an Int64; see :func:`variable_dtype`)
DTYPES: dict[str, str] = {
    "Real": "float64", "Float64": "float64", "Float32": "float32",
    "Integer": "int32", "Int8": "int8", "UInt8": "uint8", "Int16": "int16",
    "UInt16": "uint16", "Int32": "int32", "UInt32": "uint32", "Int64": "int64",
    "UInt64": "uint64", "Enumeration": "int64", "Boolean": "bool", "String": "str",
    "Binary": "bytes",
}

#: interface name -> attribute of the model description
INTERFACES = {"cs": "coSimulation", "me": "modelExchange"}


#: descriptions read in this process, by (resolved path, size, modification time)
_READ: dict[tuple[str, int, int], ModelDescription] = {}


def load_description(path: str | os.PathLike[str]) -> ModelDescription:
    """Read the model description of an FMI 2.0 or 3.0 Co-Simulation FMU.

    A description is parsed once per process and file version (path, size, modification
    time): building a scenario asks for each plant's several times, a campaign for every
    run. Callers only read it.

    Raises
    ------
    FMUError
        When the file is missing or unreadable, or the FMU is not an FMI 2.0 / 3.0
        Co-Simulation FMU.

    """
    path = Path(path)
    try:
        stat = path.stat()
    except OSError:
        stat = None
    if stat is None or not path.is_file():
        raise FMUError(f"no FMU file at {str(path)!r}")
    key = (str(path.resolve()), stat.st_size, stat.st_mtime_ns)
    known = _READ.get(key)
    if known is not None:
        return known
    md = _parse(path)
    _READ[key] = md
    return md


def _parse(path: Path) -> ModelDescription:
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises bare exceptions for broken archives
        raise FMUError(f"cannot read the model description of {str(path)!r}: {exc}") from exc
    if md.fmiVersion not in ("2.0", "3.0"):
        raise FMUError(f"{path.name}: FMI {md.fmiVersion} is not supported (only 2.0 and 3.0)")
    if md.coSimulation is None and md.modelExchange is None:
        other = "ScheduledExecution only" if getattr(md, "scheduledExecution", None) else (
            "no CoSimulation or ModelExchange element")
        raise FMUError(f"{path.name}: {other}; supported are Co-Simulation and Model Exchange")
    return md


def choose_interface(md: ModelDescription, want: str | None, *, path: Path) -> str:
    """Pick ``"cs"`` or ``"me"``: the one asked for, or the only one, or Co-Simulation.

    Raises
    ------
    FMUError
        When ``want`` names an interface the FMU does not have.

    """
    have = [k for k, attr in INTERFACES.items() if getattr(md, attr) is not None]
    if want is None:
        return have[0]
    if want not in INTERFACES:
        raise FMUError(f"{path.name}: interface {want!r}; expected one of {list(INTERFACES)}")
    if want not in have:
        raise FMUError(f"{path.name}: has no {INTERFACES[want]} interface "
                       f"(it has {', '.join(INTERFACES[k] for k in have)})")
    return want


def model_identifier(md: ModelDescription, interface: str) -> str:
    """The model identifier of ``interface`` (``"cs"`` or ``"me"``)."""
    return getattr(md, INTERFACES[interface]).modelIdentifier


def check_binary(path: Path, md: ModelDescription, interface: str) -> None:
    """Refuse an FMU with no shared library for this machine, saying which it has.

    Raises
    ------
    FMUError
        ``"no binary for linux64; it has win64"`` and the like.

    """
    from cosim_formation.fmu.platform import fmi2_platform, fmi3_platform, shared_library_suffix

    here = fmi3_platform() if md.fmiVersion.startswith("3") else fmi2_platform()
    name = model_identifier(md, interface) + shared_library_suffix()
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
    if f"binaries/{here}/{name}" in names:
        return
    folders = sorted({n.split("/")[1] for n in names
                      if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})
    has = f"it has {', '.join(folders)}" if folders else "it has no binaries"
    raise FMUError(f"{path.name}: no binary for {here} (binaries/{here}/{name}); {has}")


def variable_dtype(var: ModelVariable, md: ModelDescription) -> str:
    """The port dtype of ``var`` (see :data:`DTYPES`).

    Raises
    ------
    FMUError
        For a type that cannot be a port (Clock).

    """
    if var.type == "Enumeration" and not md.fmiVersion.startswith("3"):
        return "int32"
    dtype = DTYPES.get(var.type)
    if dtype is None:
        raise FMUError(f"{md.modelName}: variable {var.name!r} is a {var.type}; "
                       f"supported types: {sorted(DTYPES)}")
    return dtype


def variable_shape(var: ModelVariable, variables: Mapping[str, ModelVariable],
                   start: Mapping[str, Any] | None = None) -> tuple[int, ...]:
    """The shape of ``var``: ``()`` for a scalar, its ``<Dimension>`` s for an array.

    A dimension is fixed (``start``) or the value of a structural parameter (its start
    value, or the one given in ``start`` by name).
    """
    if not var.dimensions:
        return ()
    by_vr = {v.valueReference: v for v in variables.values()}
    shape = []
    for dim in var.dimensions:
        if dim.start is not None:
            shape.append(int(dim.start))
            continue
        param = dim.variable or by_vr.get(dim.valueReference)
        if param is None:
            raise FMUError(f"variable {var.name!r}: dimension refers to value reference "
                           f"{dim.valueReference}, which no variable has")
        value = (start or {}).get(param.name, param.start)
        shape.append(int(value))
    return tuple(shape)


def variable_unit(var: ModelVariable) -> str | None:
    """Return the unit of ``var`` (its own or its declared type's), or None."""
    if var.unit:
        return var.unit
    declared = var.declaredType
    return getattr(declared, "unit", None) or None


def variables_by_name(md: ModelDescription) -> dict[str, ModelVariable]:
    """Return the model variables by name."""
    return {v.name: v for v in md.modelVariables}


def port_name(variable: str) -> str:
    """Turn a variable name into a port identifier (``a.b[1]`` -> ``a_b_1``)."""
    name = re.sub(r"\W+", "_", variable).strip("_")
    if not name or name[0].isdigit():
        name = f"v_{name}"
    return name


def unknown_name_error(
    block: str, name: str, md: ModelDescription, *, what: str, causalities: tuple[str, ...]
) -> FMUError:
    """Build the error for a name the FMU does not offer with one of ``causalities``."""
    offered = [v.name for v in md.modelVariables if v.causality in causalities]
    return FMUError(
        f"block {block!r}: {md.modelName} has no {what} {name!r} "
        f"({'/'.join(causalities)} variables: {offered})"
    )


def settable(var: ModelVariable) -> bool:
    """Tell whether a start value may be set before initialisation."""
    if var.variability == "constant":
        return False
    if var.causality in ("parameter", "input", "structuralParameter"):
        return True
    return var.initial in ("exact", "approx")
