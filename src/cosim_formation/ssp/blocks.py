"""The FMUs of block cores a package needs, each with its component's values: built once.

:class:`BlockFmus` builds the FMU of a core's configuration
(:class:`~cosim_formation.native.core.CoreSpec`) with a component's values as the FMU's
own defaults (compiled in and the model description's start values, with
:func:`cosim_formation.export.block_fmu.build_block_fmu`), so that a tool that applies
no parameter set flies the scenario too. One FMU per configuration and values, kept in
the user's cache folder (``ssp-fmus/``, :mod:`cosim_formation.export.fmu_cache`) under a
key of the configuration, the values and the exporter's sources (C files and modules).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from cosim_formation.export.block_fmu import build_block_fmu
from cosim_formation.export.fmu_cache import FmuCache, sources_digest
from cosim_formation.native.core import CoreSpec


class BlockFmus:
    """Build and keep the FMUs of core configurations; call as ``fmus(spec, start)``.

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

        def build(target: Path) -> Path:
            return build_block_fmu(spec, target, start=values, what=what)

        return self._cache.get(spec.identifier, parts, build)

    def close(self) -> None:
        """Remove the scratch folder (the cached FMUs stay)."""
        self._cache.close()
