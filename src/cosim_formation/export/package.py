"""Compile an FMU's sources with the C compiler and zip the FMU, whole or not at all.

:func:`new_sources` starts an FMU's folder, :func:`finish_fmu` compiles, validates and
zips it: the sequence every exporter (the ODE models, the discrete blocks) shares.

The archive is deterministic: entries sorted, fixed timestamps and permissions, so that
building twice gives the same ``modelDescription.xml`` and ``sources/`` bytes (and, with
the same compiler, the same binary). The FMU is written to a temporary file beside the
target and moved into place only when it is complete, so that a failed build never leaves
a half-written FMU and never touches an FMU that was already there.
"""

from __future__ import annotations

import os
import shutil
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Sequence
from pathlib import Path

from cosim_formation.atomic import atomic_path
from cosim_formation.errors import ExportError
from cosim_formation.fmu.platform import (
    FMI2_HEADERS,
    FMI3_HEADERS,
    fmi2_platform,
    fmi3_platform,
    fmi_header_dir,
    shared_library_suffix,
)
from cosim_formation.fmu.validation import validation_problems
from cosim_formation.native.toolchain import FMU_FLAGS, compile_shared

#: Timestamp of every archive entry (the earliest a zip file can hold).
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def new_sources(content_dir: Path, *, files: Sequence[Path], fmi_version: int) -> Path:
    """Create ``content_dir/sources`` with the C ``files`` and the standard's headers.

    Parameters
    ----------
    content_dir : Path
        The FMU's folder (created if missing).
    files : sequence of Path
        The C files to copy into ``sources/`` (side by side, by name).
    fmi_version : {2, 3}
        Which standard's C headers to copy beside them.

    Returns
    -------
    Path
        The ``sources`` folder.

    Raises
    ------
    ExportError
        Two different files of the same name.

    """
    sources = content_dir / "sources"
    sources.mkdir(parents=True)
    seen: dict[str, Path] = {}
    for path in files:
        if path.name in seen:
            if seen[path.name] != path:
                raise ExportError(f"two C files named {path.name!r}: {seen[path.name]} and "
                                  f"{path}")
            continue
        seen[path.name] = path
        shutil.copyfile(path, sources / path.name)
    for name in FMI2_HEADERS if fmi_version == 2 else FMI3_HEADERS:
        shutil.copyfile(fmi_header_dir() / name, sources / name)
    return sources


def finish_fmu(content_dir: Path, target: Path, *, identifier: str, c_files: list[str],
               fmi_version: int, model: str, what: str) -> None:
    """Compile the binary of ``content_dir``, validate it with fmpy and zip it to ``target``.

    Parameters
    ----------
    content_dir : Path
        The FMU's folder, with ``modelDescription.xml`` and ``sources/``.
    target : Path
        The ``.fmu`` file; replaced only once the new one is whole and valid.
    identifier : str
        The model identifier (the name of the binary).
    c_files : list of str
        The C files of ``sources/`` to compile.
    fmi_version : {2, 3}
        Which standard's ``binaries/`` folder name to use.
    model : str
        Names the model in a compiler failure's message.
    what : str
        Names the FMU in a validation failure's message.

    Raises
    ------
    ExportError
        The compiler failed (a :class:`~cosim_formation.native.toolchain.CompileError`
        whose message names the model and has the compiler's output), or fmpy finds the
        FMU invalid (the message lists why); ``target`` is then untouched.

    """
    platform = fmi2_platform() if fmi_version == 2 else fmi3_platform()
    binary = content_dir / "binaries" / platform / (identifier + shared_library_suffix())
    sources = content_dir / "sources"
    compile_shared([sources / name for name in c_files], binary, include=[sources],
                   flags=FMU_FLAGS, what=f"model {model}")
    problems = validation_problems(content_dir)
    if problems:
        raise ExportError(f"{what} fails fmpy's validation:\n  " + "\n  ".join(problems))
    # the zip replaces target only once it is whole
    with atomic_path(target) as temporary, \
            zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(p for p in content_dir.rglob("*") if p.is_file()):
            name = path.relative_to(content_dir).as_posix()
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if os.access(path, os.X_OK) else 0o644) << 16
            archive.writestr(info, path.read_bytes())


def build_description_element(identifier: str, *, sources: Sequence[str]) -> ET.Element:
    """The root of a ``buildDescription.xml``: one configuration compiling ``sources``.

    Parameters
    ----------
    identifier : str
        The model identifier the build configuration is for.
    sources : sequence of str
        The C files in ``sources/`` to compile, in C99.

    Returns
    -------
    xml.etree.ElementTree.Element
        ``fmiBuildDescription``, for the caller to serialize.

    """
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": identifier})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in sources:
        ET.SubElement(files, "SourceFile", {"name": name})
    return root
