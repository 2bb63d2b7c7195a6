"""The proxy FMU of an extracted FMU: a folder that fmpy loads like the FMU itself.

:func:`proxy_folder` writes, inside the FMU's extracted folder (so it goes when that goes),
``.cosim-proxy-<interface>/`` with

- ``modelDescription.xml``: the FMU's own, unchanged;
- ``binaries/<platform>/<modelIdentifier>.so``: a copy of the proxy library of the FMU's
  FMI version (:func:`~cosim_formation.fmu.isolation.build.proxy_library`; a copy, not a
  link, so that the dynamic loader keeps one library per FMU and the proxy finds its
  configuration beside itself);
- ``binaries/<platform>/cosim-proxy.conf``: the host program, the FMU's own binary and
  resource location, the default time limit of a call, the value references of the
  float inputs the proxy may keep until the next call, of the float outputs the host
  reads after each step, and of those outputs that depend on an input, how long each side
  spins before it sleeps (:data:`SPIN`); for a binary that
  needs a Python interpreter's symbols (pythonfmu's), the interpreter's shared library
  and this process's ``sys.path`` as the host's ``PYTHONPATH``.

The folder is written once per extracted FMU and interface (whole: a temporary folder,
then a rename; a process that loses the race uses the winner's).
"""

from __future__ import annotations

import os
import shutil
import sys
import sysconfig
import tempfile
import threading
from pathlib import Path

from fmpy.model_description import ModelDescription

from cosim_formation.errors import FMUError
from cosim_formation.fmu.description import INTERFACES, model_identifier
from cosim_formation.fmu.isolation.build import host_program, proxy_library
from cosim_formation.fmu.platform import fmi2_platform, fmi3_platform, shared_library_suffix

#: the name of the configuration file beside the proxy library
CONFIG = "cosim-proxy.conf"
#: how long the proxy spins for a reply, and the host for a request, before sleeping, s
#: (none: on a machine with fewer cores than busy processes a spinning side takes the
#: core the other needs; docs/performance.md has the measurements)
SPIN = {"spin": 0.0, "host_spin": 0.0}
_lock = threading.Lock()


def _version(md: ModelDescription) -> int:
    return 3 if md.fmiVersion.startswith("3") else 2


def _platform(version: int) -> str:
    return fmi3_platform() if version == 3 else fmi2_platform()


def _scalar(variable: object) -> bool:
    return not getattr(variable, "dimensions", None)


def value_references(md: ModelDescription) -> tuple[list[int], list[int], list[int]]:
    """(float inputs, float outputs, float outputs that depend on an input), scalars only.

    An output whose dependencies are not declared depends on every input.
    """
    real = "Float64" if _version(md) == 3 else "Real"
    inputs = [v.valueReference for v in md.modelVariables
              if v.causality == "input" and v.type == real and _scalar(v)]
    outputs, feedthrough = [], []
    declared = {o.variable.name: o.dependencies for o in md.outputs}
    for v in md.modelVariables:
        if v.causality != "output" or v.type != real or not _scalar(v):
            continue
        outputs.append(v.valueReference)
        deps = declared.get(v.name)
        if inputs and (deps is None or any(d.causality == "input" for d in deps)):
            feedthrough.append(v.valueReference)
    return inputs, outputs, feedthrough


def _python_lines() -> list[str]:
    """The interpreter's shared library and module path, for a binary that embeds Python."""
    libdir, library = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY")
    if not (sysconfig.get_config_var("Py_ENABLE_SHARED") and libdir and library):
        return []
    path = Path(libdir) / library
    if not path.is_file():
        return []
    return [f"preload {path}", "env PYTHONPATH=" + os.pathsep.join(p for p in sys.path if p)]


def config_text(unzip_dir: str, md: ModelDescription, interface: str, *,
                timeout: float) -> str:
    """The proxy's ``cosim-proxy.conf`` for the FMU extracted in ``unzip_dir``."""
    version = _version(md)
    library = (Path(unzip_dir) / "binaries" / _platform(version)
               / (model_identifier(md, interface) + shared_library_suffix()))
    resources = Path(unzip_dir, "resources")
    location = resources.as_uri() if version == 2 else str(resources) + os.path.sep
    inputs, outputs, feedthrough = value_references(md)
    lines = [f"version {version}", f"host {host_program()}", f"library {library}",
             f"resources {location}", f"timeout {timeout!r}",
             "inputs " + " ".join(map(str, inputs)),
             "outputs " + " ".join(map(str, outputs)),
             "feedthrough " + " ".join(map(str, feedthrough)),
             *(f"{key} {value!r}" for key, value in SPIN.items()), *_python_lines()]
    return "\n".join(lines) + "\n"


def proxy_folder(unzip_dir: str, md: ModelDescription, interface: str, *,
                 timeout: float) -> str:
    """The proxy FMU folder of the FMU extracted in ``unzip_dir`` (written on first use).

    Parameters
    ----------
    unzip_dir : str
        The FMU's extracted folder.
    md : ModelDescription
        Its model description.
    interface : {"cs", "me"}
        The interface the proxy is loaded for.
    timeout : float
        The time limit of one call written in the configuration, s (an instance may be
        given its own: ``cosim_proxy_next_timeout``).

    Returns
    -------
    str
        The folder, to load as an extracted FMU (``unzipDirectory``).

    Raises
    ------
    CompileError
        The host or the proxy cannot be built here.
    FMUError
        The folder cannot be written.

    """
    if interface not in INTERFACES:
        raise FMUError(f"interface {interface!r} is not one of {list(INTERFACES)}")
    target = Path(unzip_dir) / f".cosim-proxy-{interface}"
    with _lock:
        if (target / "modelDescription.xml").is_file():
            return str(target)
        version = _version(md)
        library = proxy_library(version)
        try:
            stage = Path(tempfile.mkdtemp(prefix=".cosim-proxy-", dir=unzip_dir))
            binaries = stage / "binaries" / _platform(version)
            binaries.mkdir(parents=True)
            shutil.copyfile(Path(unzip_dir) / "modelDescription.xml",
                            stage / "modelDescription.xml")
            name = model_identifier(md, interface) + shared_library_suffix()
            shutil.copyfile(library, binaries / name)
            (binaries / CONFIG).write_text(
                config_text(unzip_dir, md, interface, timeout=timeout), encoding="utf-8")
            try:
                os.rename(stage, target)
            except OSError:  # another process wrote it first
                shutil.rmtree(stage, ignore_errors=True)
        except OSError as exc:
            raise FMUError(f"the proxy FMU of {md.modelName} cannot be written in "
                           f"{unzip_dir}: {exc}") from exc
    return str(target)
