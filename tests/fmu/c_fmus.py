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


def compile_model(source: str, out_dir: Path, version: int,
                  defines: dict[str, str] | None = None) -> Path:
    """Compile ``models/<source>.c`` and the stubs into a library in ``out_dir``."""
    c_file = MODELS / f"{source}.c"
    tag = "_".join(f"{k}{v}" for k, v in sorted((defines or {}).items()))
    stem = re.sub(r"\W", "_", f"{source}_{tag}" if tag else source)
    obj = out_dir / f"{stem}.o"
    flags = [f"-D{k}={v}" for k, v in (defines or {}).items()]
    subprocess.run(["gcc", "-c", "-fPIC", "-O1", "-Wall", *flags, "-I", str(fmi_header_dir()),
                    "-o", str(obj), str(c_file)], check=True, capture_output=True)
    symbols = subprocess.run(["nm", "-g", "--defined-only", str(obj)], check=True,
                             capture_output=True, text=True).stdout.split()
    missing = [f for f in _interface_functions(version) if f not in symbols]
    stubs = out_dir / f"{stem}_stubs.c"
    stubs.write_text("".join(f"int {name}(void) {{ return 3; }}\n" for name in missing))
    lib = out_dir / f"{stem}.so"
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
          libs: dict | None = None, defines: dict[str, str] | None = None) -> Path:
    """Build ``<out_dir>/<name>.fmu`` from ``models/<source>.c`` and ``models/<source>.xml``.

    ``replace`` substitutes ``@KEY@`` markers in the model description, ``defines`` are C
    preprocessor definitions; ``libs`` caches compiled libraries so that each C file is
    compiled once per set of definitions.
    """
    libs = {} if libs is None else libs
    key = (source, tuple(sorted((defines or {}).items())))
    if key not in libs:
        libs[key] = compile_model(source, out_dir, version, defines)
    xml = (MODELS / f"{source}.xml").read_text()
    for marker, value in (replace or {}).items():
        xml = xml.replace(f"@{marker}@", value)
    return package(libs[key], xml, out_dir / f"{name}.fmu", version=version,
                   identifier=source, folder=folder)
