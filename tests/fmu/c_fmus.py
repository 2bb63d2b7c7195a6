"""Build the hand-written C test FMUs of tests/fmu/models with gcc, against fmpy's headers.

The models are written independently of the project's exporter: one C file and one
``modelDescription.xml`` each. A model defines the FMI functions it needs; every other
function of the standard's interface is added as a stub that returns ``error`` (found with
``nm`` on the compiled model), so that fmpy, which binds every function, can load it.
"""

from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

from cosim_formation.fmu.platform import fmi2_platform, fmi3_platform, fmi_header_dir

MODELS = Path(__file__).parent / "models"


def _interface_functions(version: int) -> list[str]:
    header = (fmi_header_dir() / f"fmi{version}Functions.h").read_text()
    return sorted(set(re.findall(rf"#define\s+(fmi{version}\w+)\s+fmi{version}FullName", header)))


def compile_model(source: str, out_dir: Path, version: int) -> Path:
    """Compile ``models/<source>.c`` and the stubs into ``<out_dir>/<source>.so``."""
    c_file = MODELS / f"{source}.c"
    obj = out_dir / f"{source}.o"
    subprocess.run(["gcc", "-c", "-fPIC", "-O1", "-Wall", "-I", str(fmi_header_dir()),
                    "-o", str(obj), str(c_file)], check=True, capture_output=True)
    symbols = subprocess.run(["nm", "-g", "--defined-only", str(obj)], check=True,
                             capture_output=True, text=True).stdout.split()
    missing = [f for f in _interface_functions(version) if f not in symbols]
    stubs = out_dir / f"{source}_stubs.c"
    stubs.write_text("".join(f"int {name}(void) {{ return 3; }}\n" for name in missing))
    lib = out_dir / f"{source}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(lib), str(obj), str(stubs)],
                   check=True, capture_output=True)
    return lib


def package(lib: Path, xml: str, out: Path, *, version: int, identifier: str,
            folder: str | None = None) -> Path:
    """Zip a model description and the library into an ``.fmu``."""
    folder = folder or (fmi3_platform() if version == 3 else fmi2_platform())
    with zipfile.ZipFile(out, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.write(lib, f"binaries/{folder}/{identifier}.so")
    return out


def build(out_dir: Path, name: str, *, source: str, version: int,
          replace: dict[str, str] | None = None, folder: str | None = None,
          libs: dict[str, Path] | None = None) -> Path:
    """Build ``<out_dir>/<name>.fmu`` from ``models/<source>.c`` and ``models/<source>.xml``.

    ``replace`` substitutes ``@KEY@`` markers in the model description; ``libs`` caches
    compiled libraries by source so that each C file is compiled once.
    """
    libs = {} if libs is None else libs
    if source not in libs:
        libs[source] = compile_model(source, out_dir, version)
    xml = (MODELS / f"{source}.xml").read_text()
    for key, value in (replace or {}).items():
        xml = xml.replace(f"@{key}@", value)
    return package(libs[source], xml, out_dir / f"{name}.fmu", version=version,
                   identifier=source, folder=folder)
