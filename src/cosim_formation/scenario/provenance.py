"""What a run was: the scenario as flown, its plant FMUs and their hashes, the command.

:func:`run_provenance` extends the master's ``provenance`` section of summary.json
(:class:`~cosim_formation.master.engine.Provenance`, versioned) with the package version,
the command line and each option that changed the scenario, the scenario file and the
plant FMUs (names, paths, SHA-256); :func:`flown_text` is the scenario as flown (every
override applied, the plants' resolved paths), the ``scenario.toml`` of a results folder
that ``run`` flies again to the same time series.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from cosim_formation import __version__
from cosim_formation.scenario.formations import scenario_text
from cosim_formation.scenario.loader import LoadedScenario, flown_data

#: the scenario as flown, in a results folder
FLOWN = "scenario.toml"


def sha256(path: str | os.PathLike[str]) -> str:
    """The SHA-256 of a file, hex."""
    with open(path, "rb") as handle:
        return hashlib.file_digest(handle, "sha256").hexdigest()


def flown_text(loaded: LoadedScenario) -> str:
    """``scenario.toml``: the scenario as flown (see the module docstring)."""
    head = (f"# The scenario as flown (every option applied), written by cosim-formation "
            f"{__version__} from\n# {loaded.path}; 'cosim-formation run' flies it again.\n")
    return head + scenario_text(flown_data(loaded))


def run_provenance(loaded: LoadedScenario, engine: Mapping[str, Any], *,
                   command: str | None = None,
                   overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``provenance`` of summary.json: the master's section and what the run was.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario as flown.
    engine : mapping
        The master's provenance (``version``, ``engine``, ``blocks``), kept as it is.
    command : str, optional
        The command line (None: flown from Python).
    overrides : mapping, optional
        Option -> value of each option that changed the scenario (``--stop-time``, ...).

    """
    scenario: dict[str, Any] = {"path": str(loaded.path), "flown": FLOWN}
    if Path(loaded.path).is_file():
        scenario["sha256"] = sha256(loaded.path)
    return {**engine, "package_version": __version__, "command": command,
            "overrides": dict(overrides or {}), "scenario": scenario,
            # vehicle -> its plant FMU
            "fmus": {name: {"name": Path(path).name, "path": str(path), "sha256": sha256(path)}
                     for name, path in loaded.plants.items()}}
