"""Controller FMUs given to an SSP package of the formation: found in a folder.

A package builds its controllers from the models of ``QuadcopterFormation.Controllers``
(listed in :data:`~cosim_formation.blocks.controllers.CONTROLLER_MODELS`), one FMU per
set of gains (:mod:`cosim_formation.ssp.fmus`). ``export-ssp --controllers DIR`` carries
FMUs of those models from ``DIR`` instead, as they are (``cosim-formation build-fmus
--package Controllers`` writes them into ``fmus/controllers``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from cosim_formation.blocks.controllers import CONTROLLER_MODELS


def find_controllers(dirs: Sequence[str | os.PathLike[str]]) -> dict[str, Path] | None:
    """The controller FMUs from the first folder that has them all, else None."""
    for folder in map(Path, dirs):
        found = {m: folder / f"{m}.fmu" for m in CONTROLLER_MODELS}
        if all(p.is_file() for p in found.values()):
            return found
    return None
