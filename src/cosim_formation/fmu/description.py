"""Read an FMU's model description and answer questions about its variables."""

from __future__ import annotations

import os
import re
from pathlib import Path

from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ModelVariable

from cosim_formation.errors import FMUError

#: the type names of a 64-bit real in FMI 2.0 and FMI 3.0
REAL_TYPES = frozenset({"Real", "Float64"})


def load_description(path: str | os.PathLike[str]) -> ModelDescription:
    """Read the model description of an FMI 2.0 or 3.0 Co-Simulation FMU.

    Raises
    ------
    FMUError
        When the file is missing or unreadable, or the FMU is not an FMI 2.0 / 3.0
        Co-Simulation FMU.

    """
    path = Path(path)
    if not path.is_file():
        raise FMUError(f"no FMU file at {str(path)!r}")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises bare exceptions for broken archives
        raise FMUError(f"cannot read the model description of {str(path)!r}: {exc}") from exc
    if md.fmiVersion not in ("2.0", "3.0"):
        raise FMUError(f"{path.name}: FMI version {md.fmiVersion!r}; expected 2.0 or 3.0")
    if md.coSimulation is None:
        raise FMUError(f"{path.name}: not a Co-Simulation FMU (no CoSimulation element)")
    return md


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
