"""FMUs of the Modelica library's models with given parameter defaults, built once, kept.

A package of a scenario (``export-ssp``) needs the plants and the controllers with the
scenario's values as their own defaults, one FMU per parameterisation, so that a tool
that applies no parameter set still flies the scenario. :class:`ModelicaFmus` builds
them from the Modelica library (:func:`~cosim_formation.export.build.write_model_fmu`
with :func:`~cosim_formation.export.frontend.with_parameter_values`) and keeps them in
the user's cache folder (``modelica-fmus/``), named by a digest of the model, the values,
the FMI version, the library's files, the tools' versions and the exporter's sources.
The library is parsed and each model flattened at most once per object.

:meth:`ModelicaFmus.model_of` tells whether an FMU is one of the library's models as
this exporter builds it (its GUID or instantiation token is the one a build of the
library's model gives), so that it can be rebuilt with other defaults without changing
what it computes.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

from cosim_formation.export.fmu_cache import FmuCache, sources_digest

if TYPE_CHECKING:
    from cosim_formation.export.frontend import FlatModel, ParsedLibrary
    from cosim_formation.export.model_description import ToolVersions

#: what generationTool of an FMU this exporter built starts with
GENERATION_TOOL = "cosim-formation"


def library_digest(folder: Path) -> str:
    """A digest of every ``.mo`` and ``package.order`` file below ``folder``."""
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*")):
        if path.is_file() and (path.suffix == ".mo" or path.name == "package.order"):
            digest.update(path.relative_to(folder).as_posix().encode() + b"\0"
                          + path.read_bytes())
    return digest.hexdigest()


class ModelicaFmus:
    """Build and keep FMUs of the library's models; call as ``fmus(model, start)``.

    Parameters
    ----------
    modelica_dir : path-like, optional
        The Modelica library (:func:`~cosim_formation.export.build.default_modelica_dir`
        by default).
    cache : Path, optional
        Keep the FMUs here instead of the user's cache folder.

    """

    def __init__(self, modelica_dir: str | os.PathLike[str] | None = None, *,
                 cache: Path | None = None) -> None:
        from cosim_formation.export.build import default_modelica_dir

        self.modelica_dir = Path(modelica_dir) if modelica_dir is not None else \
            default_modelica_dir()
        self._cache = FmuCache("modelica-fmus", cache)
        self._models: dict[str, FlatModel] = {}
        self._digest: str | None = None
        self._ours: dict[tuple[str, float], str | None] = {}

    # --- the library ------------------------------------------------------------------
    @cached_property
    def library(self) -> ParsedLibrary:
        """The parsed library (parsed on first use)."""
        from cosim_formation.export.frontend import parse_library

        return parse_library(self.modelica_dir)

    @cached_property
    def tools(self) -> ToolVersions:
        """The versions of the tools that build the FMUs."""
        from cosim_formation.export.model_description import ToolVersions

        return ToolVersions.installed()

    def flat(self, model_name: str) -> FlatModel:
        """The flattened model ``model_name`` (a full class name), flattened once.

        Raises
        ------
        ExportError
            What :func:`~cosim_formation.export.frontend.flatten_model` raises.

        """
        if model_name not in self._models:
            from cosim_formation.export.frontend import flatten_model

            self._models[model_name] = flatten_model(self.library, model_name)
        return self._models[model_name]

    def model(self, model_name: str, start: Mapping[str, float] | None = None, *,
              what: str | None = None) -> FlatModel:
        """The flattened model with ``start`` as its parameters' defaults.

        Raises
        ------
        ExportError
            An unknown parameter or a value it cannot take.

        """
        from cosim_formation.export.frontend import with_parameter_values

        model = self.flat(model_name)
        return with_parameter_values(model, start, what=what) if start else model

    # --- FMUs -------------------------------------------------------------------------
    def __call__(self, model_name: str, start: Mapping[str, float] | None = None, *,
                 fmi_version: int = 2, what: str | None = None) -> Path:
        """The FMU of ``model_name`` with ``start`` as defaults (built once, then kept).

        Parameters
        ----------
        model_name : str
            A full class name of the library (``QuadcopterFormation.Plants.LinearHover``).
        start : mapping of str to float, optional
            Parameter name -> default value.
        fmi_version : {2, 3}
            FMI 2.0 or 3.0 (Co-Simulation and Model Exchange).
        what : str, optional
            Names the FMU in messages (a component of a package).

        Raises
        ------
        ExportError
            An unknown model or parameter, a value it cannot take, a failed build.

        """
        from cosim_formation.export.build import fmi_version_of

        version = fmi_version_of(fmi_version)
        values = {name: float(value) for name, value in sorted((start or {}).items())}
        if self._digest is None:
            self._digest = library_digest(self.modelica_dir) + sources_digest()
        parts = [model_name.encode(), str(fmi_version).encode(), repr(values).encode(),
                 self._digest.encode(), self.tools.text().encode()]

        def build(target: Path) -> Path:
            from cosim_formation.export.build import write_model_fmu

            model = self.model(model_name, values, what=what)
            return write_model_fmu(model, target, tools=self.tools, version=version)

        return self._cache.get(model_name.rsplit(".", 1)[-1], parts, build)

    def defaults_of(self, fmu: str | os.PathLike[str]) -> dict[str, float]:
        """The start values of ``fmu``'s parameters (the integrator tolerance left out)."""
        from cosim_formation.export.frontend import TOLERANCE_NAME
        from cosim_formation.fmu.description import load_description

        md = load_description(str(fmu))
        return {v.name: float(v.start) for v in md.modelVariables
                if v.causality == "parameter" and v.name != TOLERANCE_NAME
                and v.start is not None}

    def model_in(self, fmu: str | os.PathLike[str]) -> FlatModel | None:
        """The library's model that ``fmu`` is, with the FMU's defaults, or None.

        None when :meth:`model_of` says the FMU is not one of the library's models.
        """
        name = self.model_of(fmu)
        if name is None:
            return None
        return self.model(name, self.defaults_of(fmu))

    def model_of(self, fmu: str | os.PathLike[str]) -> str | None:
        """The library's model that ``fmu`` is, as this exporter builds it, or None.

        None for an FMU of another tool, of a model the library does not have, or built
        from another version of the model or with other tools: its GUID is not the one a
        build of the library's model with the FMU's own parameter defaults gives.
        """
        path = Path(fmu)
        key = (str(path.resolve()), path.stat().st_mtime)
        if key not in self._ours:
            self._ours[key] = self._model_of(path)
        return self._ours[key]

    def _model_of(self, path: Path) -> str | None:
        from cosim_formation.errors import CosimError
        from cosim_formation.export.build import FMI_VERSIONS
        from cosim_formation.fmu.description import load_description

        md = load_description(str(path))
        if not (md.generationTool or "").startswith(GENERATION_TOOL):
            return None
        name = md.modelName
        version = FMI_VERSIONS.get(int(str(md.fmiVersion).split(".")[0]))
        if name not in self.library.class_files or version is None:
            return None
        try:
            # the GUID (FMI 2.0) or instantiation token (3.0) of a build with its defaults
            identity = version.identity(self.model(name, self.defaults_of(path)), self.tools)
        except (CosimError, ValueError):
            return None
        return name if identity == md.guid else None

    def close(self) -> None:
        """Remove the scratch folder (FMUs in the user's cache folder stay)."""
        self._cache.close()
