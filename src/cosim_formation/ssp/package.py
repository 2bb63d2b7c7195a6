"""Pack a system of FMUs into an SSP 1.0 file (a zip archive).

Layout: ``SystemStructure.ssd`` at the root, every FMU once in ``resources/`` (FMUs shared
by several components are stored once), one parameter set per component in ``ssv/``.
The archive is written whole or not at all (:mod:`cosim_formation.atomic`).
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

from cosim_formation.atomic import atomic_path
from cosim_formation.errors import ExportError
from cosim_formation.ssp.ssd import ssd_xml, ssv_xml
from cosim_formation.ssp.system import SystemSpec

SSD_NAME = "SystemStructure.ssd"


def resource_names(system: SystemSpec) -> dict[str, str]:
    """Component name -> ``resources/<file>.fmu`` (one entry per distinct FMU file)."""
    by_file: dict[Path, str] = {}
    taken: set[str] = set()
    names = {}
    for comp in system.components:
        path = Path(comp.fmu).resolve()
        if path not in by_file:
            stem, n = path.stem, 1
            while f"{stem}.fmu" in taken:
                n += 1
                stem = f"{path.stem}_{n}"
            taken.add(f"{stem}.fmu")
            by_file[path] = f"resources/{stem}.fmu"
        names[comp.name] = by_file[path]
    return names


def write_ssp(system: SystemSpec, path: str | os.PathLike[str]) -> Path:
    """Write ``system`` as the SSP file ``path``.

    Raises
    ------
    ExportError
        When an FMU is missing or the file cannot be written.

    """
    path = Path(path)
    missing = [f"{c.name}: {c.fmu}" for c in system.components if not Path(c.fmu).is_file()]
    if missing:
        raise ExportError(f"SSP {path.name}: FMU files not found: {missing}")
    resources = resource_names(system)
    try:
        with atomic_path(path) as staging, zipfile.ZipFile(
                staging, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(SSD_NAME, ssd_xml(system, resources=resources))
            for comp in system.components:
                if comp.parameters:
                    zf.writestr(f"ssv/{comp.name}.ssv", ssv_xml(comp.parameters))
            for resource, fmu in {resources[c.name]: c.fmu for c in system.components}.items():
                zf.write(fmu, resource)
    except OSError as exc:
        raise ExportError(f"SSP {path}: cannot write the file ({exc})") from exc
    return path
