"""The controller FMUs an SSP package of the formation needs: found, or built on demand.

They are the models of ``QuadcopterFormation.Controllers`` listed in
:data:`~cosim_formation.ssp.system.CONTROLLER_MODELS`, exported by
``cosim-formation build-fmus --package Controllers`` into ``fmus/controllers``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from cosim_formation.ssp.system import CONTROLLER_MODELS

SOURCE_TREE = Path(__file__).resolve().parents[3]


def default_controller_dirs() -> list[Path]:
    """``./fmus/controllers`` and the ``fmus/controllers`` folder of this source tree."""
    return [Path.cwd() / "fmus" / "controllers", SOURCE_TREE / "fmus" / "controllers"]


def find_controllers(dirs: Sequence[str | os.PathLike[str]]) -> dict[str, Path] | None:
    """The controller FMUs from the first folder that has them all, else None."""
    for folder in map(Path, dirs):
        found = {m: folder / f"{m}.fmu" for m in CONTROLLER_MODELS}
        if all(p.is_file() for p in found.values()):
            return found
    return None


def build_controllers(out_dir: str | os.PathLike[str], *,
                      modelica_dir: str | os.PathLike[str] | None = None) -> dict[str, Path]:
    """Export the controller FMUs (FMI 2.0) into ``out_dir``.

    Raises
    ------
    ExportError
        When the Modelica sources cannot be found or exported.

    """
    from cosim_formation.export import build_fmus
    from cosim_formation.export.build import CONTROLLERS_PACKAGE

    return build_fmus(out_dir=Path(out_dir), models=list(CONTROLLER_MODELS),
                      modelica_dir=None if modelica_dir is None else Path(modelica_dir),
                      package=CONTROLLERS_PACKAGE)
