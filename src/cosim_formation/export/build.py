"""Export Modelica models to FMI 2.0 or 3.0 FMUs (Co-Simulation and Model Exchange).

The route: pymoca flattens the class into CasADi expressions (``frontend``), CasADi
generates plain C for them (``codegen``), the generic FMI shell with its embedded
Dormand-Prince 5(4) integrator (``c/``) wraps that C, the C compiler makes the binary
(``package``), fmpy's validation checks the result, and the FMU is zipped into place whole
or not at all. ``manifest`` then describes every FMU of the folder in its README.md.

FMI 2.0 and 3.0 share all of it but the shell, the headers, the model description and the
binaries folder name: :class:`FMIVersion` holds those differences, and
:func:`write_model_fmu` writes each version's model description.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from cosim_formation.errors import ExportError
from cosim_formation.export.codegen import write_model_code
from cosim_formation.export.frontend import (
    FlatModel,
    ParsedLibrary,
    flatten_model,
    parse_library,
)
from cosim_formation.export.manifest import write_manifest
from cosim_formation.export.model_description import (
    ToolVersions,
    instantiation_token,
    model_description3_xml,
    model_description_xml,
    model_guid,
    serialize,
)
from cosim_formation.export.package import build_description_element, finish_fmu, new_sources
from cosim_formation.resources import modelica_dir as default_modelica_dir

#: The package whose models ``build-fmus`` exports by default.
PLANTS_PACKAGE = "QuadcopterFormation.Plants"
#: The package of the formation's controllers (``build-fmus --package Controllers``).
CONTROLLERS_PACKAGE = "QuadcopterFormation.Controllers"
#: The generic FMI shells' C files, shipped with this package.
SHELL_DIR = Path(__file__).parent / "c"
#: The shell's files both FMI versions use.
CORE_FILES = ("model_core.c", "model_core.h", "shell_common.c", "shell_common.h",
              "shell_phases.h", "dopri5.c", "dopri5.h", "model_interface.h")


@dataclass(frozen=True)
class FMIVersion:
    """What differs between an FMI 2.0 and an FMI 3.0 export.

    Attributes
    ----------
    number : int
        2 or 3 (which headers and ``binaries/`` folder name, see :mod:`.package`).
    label : str
        ``"FMI 2.0"`` or ``"FMI 3.0"``, for messages.
    shell : str
        The shell's C file in :data:`SHELL_DIR`.
    common : str
        The header it shares with the discrete blocks' interface of the same version.
    identity : callable
        ``(model, tools) -> str``: the GUID (2.0) or instantiation token (3.0).

    """

    number: int
    label: str
    shell: str
    common: str
    identity: Callable[[FlatModel, ToolVersions], str]


FMI_VERSIONS = {
    2: FMIVersion(2, "FMI 2.0", "fmi2_shell.c", "fmi2_common.h", model_guid),
    3: FMIVersion(3, "FMI 3.0", "fmi3_shell.c", "fmi3_common.h", instantiation_token),
}


def fmi_version_of(number: int) -> FMIVersion:
    """The :class:`FMIVersion` of ``number`` (2 or 3), else ExportError."""
    if number not in FMI_VERSIONS:
        raise ExportError(f"FMI version must be 2 or 3, got {number!r}")
    return FMI_VERSIONS[number]


def plant_models(library: ParsedLibrary, package: str = PLANTS_PACKAGE) -> list[str]:
    """Full names of the models of ``package``, in ``package.order`` order."""
    prefix = package + "."
    depth = package.count(".") + 1
    names = [n for n in library.class_files if n.startswith(prefix) and n.count(".") == depth]
    package_file = library.class_files.get(package)
    order: list[str] = []
    if package_file is not None and (package_file.parent / "package.order").is_file():
        order = (package_file.parent / "package.order").read_text().split()
    rank = {prefix + short: i for i, short in enumerate(order)}
    return sorted(names, key=lambda n: (rank.get(n, len(rank)), n))


def resolve_models(library: ParsedLibrary, requested: Sequence[str] | None,
                   package: str = PLANTS_PACKAGE) -> list[str]:
    """Full class names of the requested models (short names allowed), all of ``package``.

    Raises
    ------
    ExportError
        A name that matches no model; the message lists the models there are.

    """
    available = plant_models(library, package)
    if not available:
        raise ExportError(f"package {package} has no models to export (is it in the "
                          "Modelica folder, with a package.mo?)")
    if not requested:
        return available
    resolved = []
    for name in requested:
        if name in library.class_files:
            resolved.append(name)
            continue
        matches = [n for n in available if n.rsplit(".", 1)[-1] == name]
        if not matches:
            names = ", ".join(n.rsplit(".", 1)[-1] for n in available)
            raise ExportError(f"no model named '{name}'; the models of {package} are: {names}")
        resolved.append(matches[0])
    return resolved


def build_fmus(
    *,
    out_dir: Path,
    models: Sequence[str] | None = None,
    modelica_dir: Path | None = None,
    fmi_version: int = 2,
    package: str = PLANTS_PACKAGE,
) -> dict[str, Path]:
    """Export Modelica models to FMUs in ``out_dir`` and describe them in its README.md.

    Parameters
    ----------
    out_dir : Path
        Folder of the FMUs (created if missing).
    models : sequence of str, optional
        Model names, short (``Nonlinear``) or full; every plant model by default.
    modelica_dir : Path, optional
        Folder with the Modelica package; :func:`default_modelica_dir` by default.
    fmi_version : int
        2 (FMI 2.0, the default) or 3 (FMI 3.0); both with Co-Simulation and Model
        Exchange from the same generated model code.
    package : str
        The Modelica package whose models are exported (short names are looked up there);
        :data:`PLANTS_PACKAGE` by default, :data:`CONTROLLERS_PACKAGE` for the controllers.

    Returns
    -------
    dict of str to Path
        Model identifier (``Nonlinear``) to the FMU written.

    Raises
    ------
    ExportError
        A model that does not parse, flatten, compile or validate. FMUs written before
        the failure stay; the failing one is not written.

    """
    version = fmi_version_of(fmi_version)
    library = parse_library(modelica_dir or default_modelica_dir())
    tools = ToolVersions.installed()
    out_dir = Path(out_dir)
    written: dict[str, Path] = {}
    for name in resolve_models(library, models, package):
        model = flatten_model(library, name)
        path = write_model_fmu(model, out_dir / f"{model.identifier}.fmu", tools=tools,
                               version=version)
        written[path.stem] = path
    write_manifest(out_dir)
    return written


def write_model_fmu(model: FlatModel, target: Path, *, tools: ToolVersions,
                    version: FMIVersion = FMI_VERSIONS[2]) -> Path:
    """Generate, compile, describe, validate and zip the FMU of a flattened model.

    Parameters
    ----------
    model : FlatModel
        The model, with its parameters' default values.
    target : Path
        The ``.fmu`` to write; replaced only once the new one is whole and valid.
    tools : ToolVersions
        Written into ``generationTool`` and part of the GUID.
    version : FMIVersion
        FMI 2.0 or 3.0.

    Raises
    ------
    ExportError
        A compiler failure or an FMU fmpy finds invalid; ``target`` is then untouched.

    """
    identity = version.identity(model, tools)
    with tempfile.TemporaryDirectory(prefix="cosim-fmu-") as tmp:
        content = Path(tmp) / model.identifier
        shell = (version.shell, version.common, *CORE_FILES)
        sources = new_sources(content, files=[SHELL_DIR / n for n in shell],
                              fmi_version=version.number)
        c_files = sorted([n for n in shell if n.endswith(".c")]
                         + write_model_code(model, sources, guid=identity))
        if version.number == 2:
            description = model_description_xml(model, guid=identity, sources=c_files,
                                                 tools=tools)
        else:
            description = model_description3_xml(model, token=identity, tools=tools)
            (sources / "buildDescription.xml").write_bytes(
                serialize(build_description_element(model.identifier, sources=c_files)))
        (content / "modelDescription.xml").write_bytes(description)
        finish_fmu(content, target, identifier=model.identifier, c_files=c_files,
                   fmi_version=version.number, model=model.name,
                   what=f"model {model.name}: the {version.label} FMU")
    return target
