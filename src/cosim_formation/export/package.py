"""Compile an FMU's sources with the C compiler and zip the FMU, whole or not at all.

The archive is deterministic: entries sorted, fixed timestamps and permissions, so that
building twice gives the same ``modelDescription.xml`` and ``sources/`` bytes (and, with
the same compiler, the same binary). The FMU is written to a temporary file beside the
target and moved into place only when it is complete, so that a failed build never leaves
a half-written FMU and never touches an FMU that was already there.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

from cosim_formation.atomic import atomic_path
from cosim_formation.errors import ExportError

#: Timestamp of every archive entry (the earliest a zip file can hold).
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
#: ``-ffp-contract=off``: no fused multiply-add, so an FMU's bits do not depend on the
#: compiler's default (clang fuses within expressions, GCC outside ISO mode)
_C_FLAGS = ("-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off", "-fvisibility=hidden",
            "-Wall", "-Wno-unused-function", "-Wno-unused-variable")


def compiler() -> str:
    """The C compiler to use: ``$CC``, else ``gcc``, else ``cc``.

    Raises
    ------
    ExportError
        When none is found.

    """
    for candidate in (os.environ.get("CC"), "gcc", "cc"):
        if candidate and shutil.which(candidate):
            return candidate
    raise ExportError("no C compiler found: install gcc or set CC")


def compile_binary(sources_dir: Path, c_files: list[str], output: Path, *, model: str) -> None:
    """Compile ``c_files`` of ``sources_dir`` into the shared library ``output``.

    Raises
    ------
    ExportError
        The compiler failed; the message names the model and has the compiler's output.

    """
    output.parent.mkdir(parents=True, exist_ok=True)
    command = [compiler(), *_C_FLAGS, "-I", str(sources_dir), "-o", str(output),
               *[str(sources_dir / name) for name in c_files], "-lm"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise ExportError(
            f"model {model}: the C compiler failed (exit {result.returncode}):\n"
            f"{result.stderr.strip()}"
        )


def write_fmu_atomically(content_dir: Path, target: Path) -> None:
    """Zip ``content_dir`` into ``target``, replacing it only once the archive is whole.

    Parameters
    ----------
    content_dir : Path
        Folder with ``modelDescription.xml``, ``binaries/``, ``sources/``.
    target : Path
        The ``.fmu`` file to write.

    """
    with atomic_path(target) as temporary, \
            zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(p for p in content_dir.rglob("*") if p.is_file()):
            name = path.relative_to(content_dir).as_posix()
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if os.access(path, os.X_OK) else 0o644) << 16
            archive.writestr(info, path.read_bytes())
