"""Export one Modelica model to an FMI 3.0 FMU (Co-Simulation and Model Exchange).

The same route as the FMI 2.0 export (:mod:`cosim_formation.export.build`) and the same
generated model C code; only the shell (``c/fmi3_shell.c``), the headers, the model
description (:mod:`cosim_formation.export.model_description3`), the
``sources/buildDescription.xml`` and the binaries folder (``x86_64-linux`` etc.) differ.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from cosim_formation.errors import ExportError
from cosim_formation.export.codegen import write_model_code
from cosim_formation.export.frontend import ParsedLibrary, flatten_model
from cosim_formation.export.model_description import ToolVersions
from cosim_formation.export.model_description3 import (
    build_description_xml,
    instantiation_token,
    model_description3_xml,
)
from cosim_formation.export.package import compile_binary, write_fmu_atomically
from cosim_formation.fmu.platform import (
    FMI3_HEADERS,
    fmi3_platform,
    fmi_header_dir,
    shared_library_suffix,
)
from cosim_formation.fmu.validation import validation_problems

#: The generic FMI 3.0 shell's C files, shipped with this package.
SHELL_DIR = Path(__file__).parent / "c"
SHELL3_FILES = ("fmi3_shell.c", "dopri5.c", "dopri5.h", "model_interface.h")


def build_fmu3(library: ParsedLibrary, model_name: str, *, out_dir: Path,
               tools: ToolVersions) -> Path:
    """Export one model to the FMI 3.0 FMU ``out_dir/<identifier>.fmu``.

    Parameters
    ----------
    library : ParsedLibrary
        The parsed Modelica package.
    model_name : str
        Full class name of the model.
    out_dir : Path
        Folder of the FMU (created if missing).
    tools : ToolVersions
        Written into the model description.

    Returns
    -------
    Path
        The FMU written.

    Raises
    ------
    ExportError
        The model does not flatten, compile or validate; no FMU is written then.

    """
    model = flatten_model(library, model_name)
    token = instantiation_token(model, tools)
    with tempfile.TemporaryDirectory(prefix="cosim-fmu3-") as tmp:
        content = Path(tmp) / model.identifier
        sources = content / "sources"
        sources.mkdir(parents=True)
        for name in SHELL3_FILES:
            shutil.copyfile(SHELL_DIR / name, sources / name)
        for name in FMI3_HEADERS:
            shutil.copyfile(fmi_header_dir() / name, sources / name)
        c_files = sorted([n for n in SHELL3_FILES if n.endswith(".c")]
                         + write_model_code(model, sources, guid=token))
        (sources / "buildDescription.xml").write_bytes(
            build_description_xml(model, sources=c_files))
        (content / "modelDescription.xml").write_bytes(
            model_description3_xml(model, token=token, tools=tools))
        binary = content / "binaries" / fmi3_platform() / (
            model.identifier + shared_library_suffix())
        compile_binary(sources, c_files, binary, model=model_name)
        problems = validation_problems(content)
        if problems:
            raise ExportError(
                f"model {model_name}: the FMI 3.0 FMU fails fmpy's validation:\n  "
                + "\n  ".join(problems)
            )
        target = out_dir / f"{model.identifier}.fmu"
        write_fmu_atomically(content, target)
    return target
