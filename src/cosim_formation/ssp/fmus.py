"""The FMU file of each component of a package, with the component's values as defaults.

A tool that applies no parameter set (many do not read an SSD's ParameterBindings) runs
every FMU on its own defaults; so each FMU a package writes carries its component's
values itself, compiled in and as the model description's start values, one FMU per
parameterisation (content-addressed names; components with the same values share one):

- a block with a C core: its core's FMU with the values
  (:class:`BlockFmus`);
- a controller (a model of the Modelica library's ``Controllers`` package): the model
  exported with its gains as parameter defaults
  (:class:`~cosim_formation.export.modelica_fmus.ModelicaFmus`);
- a plant FMU this exporter built from the library's model (its GUID says so): rebuilt
  with the vehicle's values as defaults, same model, same FMI version;
- any other FMU (a plant from another tool, controller FMUs given with ``--controllers``)
  cannot be rebuilt: it is carried as it is, its values in its ``.ssv`` only, and
  :attr:`PackageFmus.carried` says which (``export-ssp`` prints it in one line).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from pathlib import Path

from cosim_formation.export.block_fmu import build_block_fmu
from cosim_formation.export.build import CONTROLLERS_PACKAGE
from cosim_formation.export.fmu_cache import FmuCache, sources_digest
from cosim_formation.export.modelica_fmus import ModelicaFmus
from cosim_formation.master.forms import FmuComponent, ModelicaModel
from cosim_formation.native.core import CoreSpec


class BlockFmus:
    """Build and keep the FMUs of core configurations; call as ``fmus(spec, start)``.

    The FMU of a core's configuration (:class:`~cosim_formation.native.core.CoreSpec`)
    has a component's values as its own defaults (compiled in and the model description's
    start values, with :func:`cosim_formation.export.block_fmu.build_block_fmu`), so that
    a tool that applies no parameter set flies the scenario too. One FMU per configuration
    and values is built once and kept in the user's cache folder (``ssp-fmus/``,
    :mod:`cosim_formation.export.fmu_cache`) under a key of the configuration, the values
    and the exporter's sources (C files and modules).

    Parameters
    ----------
    cache : Path or None
        Folder that keeps the FMUs between runs (default: ``ssp-fmus/`` in the user's
        cache folder, or a scratch folder when the cache is off).

    """

    def __init__(self, cache: Path | None = None) -> None:
        self._cache = FmuCache("ssp-fmus", cache)
        self._digest = sources_digest()

    def __call__(self, spec: CoreSpec, start: Mapping[str, float | int] | None = None, *,
                 what: str | None = None) -> Path:
        """The FMU (FMI 2.0) of ``spec`` with ``start`` as its defaults.

        Raises
        ------
        ExportError
            A name that is no parameter or input of the core, or a build that fails.

        """
        values = dict(sorted((start or {}).items()))
        parts = [repr((spec, values, self._digest)).encode(),
                 *(path.read_bytes() for path in spec.files)]
        return self._cache.get(spec.identifier, parts,
                               partial(build_block_fmu, spec, start=values, what=what))

    def close(self) -> None:
        """Remove the scratch folder (the cached FMUs stay)."""
        self._cache.close()


class PackageFmus:
    """The FMU of each component; call as ``fmus(component)``.

    Parameters
    ----------
    blocks : BlockFmus, optional
        Builds the cores' FMUs (a new one by default).
    modelica : ModelicaFmus, optional
        Builds the library's models (a new one, on the library found, by default).
    controllers : mapping of str to Path, optional
        Controller FMUs to carry as they are instead (model identifier -> FMU).

    """

    def __init__(self, *, blocks: BlockFmus | None = None,
                 modelica: ModelicaFmus | None = None,
                 controllers: Mapping[str, Path] | None = None) -> None:
        self.blocks = blocks or BlockFmus()
        self.modelica = modelica or ModelicaFmus()
        self.controllers = dict(controllers or {})
        #: component name -> the FMU carried as it is (its values in its .ssv only)
        self.carried: dict[str, Path] = {}

    def __call__(self, component: FmuComponent) -> Path:
        """The FMU of ``component``, its values as its defaults where it can be built.

        Raises
        ------
        ExportError
            A value an FMU cannot take, or a build that fails.

        """
        source, values = component.source, dict(component.parameters)
        what = f"component {component.name!r}"
        if isinstance(source, CoreSpec):
            return self.blocks(source, values, what=what)
        if isinstance(source, ModelicaModel):
            if source.name in self.controllers:
                return self._carry(component.name, Path(self.controllers[source.name]))
            return self.modelica(f"{CONTROLLERS_PACKAGE}.{source.name}", values, what=what)
        path = Path(source)
        model = self.modelica.model_of(path)
        if model is None:
            return self._carry(component.name, path)
        from cosim_formation.fmu.description import load_description

        md = load_description(str(path))
        names = {p.name for p in self.modelica.flat(model).parameters}
        # the FMU's own defaults where the component sets nothing (a plant built with
        # other defaults than the library's keeps them, as the master flies it)
        start = {n: float(v) for n, v in {**self.modelica.defaults_of(path), **values}.items()
                 if n in names}
        return self.modelica(model, start, fmi_version=int(str(md.fmiVersion)[0]), what=what)

    def _carry(self, name: str, path: Path) -> Path:
        self.carried[name] = path
        return path

    def note(self) -> str | None:
        """One line about the FMUs carried as they are, or None when there are none."""
        if not self.carried:
            return None
        listed = ", ".join(f"{c} ({p.name})" for c, p in self.carried.items())
        return (f"carried as they are, with their values only in their .ssv files (a tool "
                f"must apply the parameter set to fly the scenario): {listed}")

    def close(self) -> None:
        """Remove the scratch folders (the cached FMUs stay)."""
        self.blocks.close()
        self.modelica.close()
