"""fmpy's validation of an FMU's modelDescription.xml and archive."""

from __future__ import annotations

from pathlib import Path


def validation_problems(path: Path) -> list[str]:
    """Problems fmpy's ``validate_fmu`` finds in an FMU (empty when it is valid).

    Parameters
    ----------
    path : Path
        An ``.fmu`` file or a folder with an extracted FMU.

    Returns
    -------
    list of str
        One message per problem.

    """
    from fmpy.validation import validate_fmu

    return list(validate_fmu(str(path)))
