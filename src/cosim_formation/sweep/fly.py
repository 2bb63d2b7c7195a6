"""Fly one run of a campaign again, as ``run`` flies a scenario: its files and figures.

``cosim-formation sweep CAMPAIGN --fly N`` makes run N's scenario (the base, ``[set]``,
its drawn parameter values and seed: :func:`cosim_formation.sweep.sampling.spec`, the
same on every machine) and writes it like ``run`` does into ``DIR/run-NNNNNN/``: the time
series, summary.json, the figures, report.html and scenario.toml (which ``run`` flies
again).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from cosim_formation.atomic import check_output, output_lock
from cosim_formation.atomic import identity as output_identity
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario.loader import scenario_from_data
from cosim_formation.scenario.run import Outcome, run_scenario
from cosim_formation.scenario.swap import check_plants
from cosim_formation.sweep import sampling
from cosim_formation.sweep.campaign import LoadedCampaign


def run_folder(out: Path, index: int) -> Path:
    """The folder of run ``index`` flown again: ``DIR/run-NNNNNN``."""
    return Path(out) / f"run-{index:06d}"


def fly_again(loaded: LoadedCampaign, index: int, *, out_dir: str | os.PathLike[str],
              progress: bool = False, figures: bool = True, force: bool = False,
              command: str | None = None) -> tuple[Outcome, Path, dict[str, Any]]:
    """Fly run ``index`` of a campaign and write it like ``run`` (see the module docstring).

    Returns
    -------
    outcome : Outcome
        The run's outcome (its record and summary).
    folder : Path
        Where it was written.
    values : dict
        The run's parameter values.

    Raises
    ------
    ScenarioError
        No run ``index`` (naming the campaign's runs), or the run's values are invalid.

    """
    total = loaded.campaign.total_runs
    if not 0 <= index < total:
        raise ScenarioError(f"--fly {index}: {loaded.path} has runs 0 to {total - 1}")
    run = sampling.spec(loaded, index)
    folder = run_folder(Path(out_dir), index)
    identity = output_identity("sweep", loaded.path, {"--fly": index})
    check_output(folder, folder=True, identity=identity, force=force)
    scenario = scenario_from_data(run.scenario, path=loaded.base_path,
                                  source=f"{loaded.path} run {index}",
                                  fmu_dirs=loaded.fmu_dirs)
    check_plants(scenario)
    overrides: dict[str, Any] = {"--fly": index, **{f"parameter {k}": v
                                                    for k, v in run.values.items()}}
    if run.scenario_seed is not None:
        overrides["simulation.seed"] = run.scenario_seed
    with output_lock(folder):
        outcome = run_scenario(scenario, out_dir=folder, progress=progress, figures=figures,
                               command=command, overrides=overrides, identity=identity)
    return outcome, folder, dict(run.values)
