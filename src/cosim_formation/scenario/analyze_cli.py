"""``cosim-formation analyze [SCENARIO] [--out DIR]``: design and stability analysis.

The ``[design]`` table is validated by the scenario schema (:class:`~cosim_formation.
scenario.schema.Design`), with the messages ``run`` gives, and turned into the design's
models and weights by :mod:`cosim_formation.scenario.design_models`, as ``run`` does:

- a whole scenario (a file with ``[[vehicles]]``) is validated whole; the design masses
  default to the leader's and the first follower's masses, ``method = "from-plant"``
  linearises their plant FMUs; ``analyze`` then analyses the design ``run`` flies;
- a file with only ``[design]`` (other tables are ignored) is designed on the paper's
  masses, with ``method = "paper"`` only.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from cosim_formation.atomic import check_output, staged_folder, write_text_atomically
from cosim_formation.atomic import identity as output_identity
from cosim_formation.control import LinearModel, linear_model
from cosim_formation.control.analysis import (
    PAPER_TRANSFER,
    analyze,
    closed_loop_transfers,
    open_loop_transfer,
)
from cosim_formation.control.compensation_analysis import compensation_summary
from cosim_formation.control.paper import PAPER_FOLLOWER_MASS, PAPER_LEADER_MASS
from cosim_formation.control.plot import plot_sigma
from cosim_formation.control.report import format_report
from cosim_formation.errors import ScenarioError
from cosim_formation.resources import resolve_scenario
from cosim_formation.scenario.design_models import DesignModels, leader_poles, weights
from cosim_formation.scenario.loader import read_toml, scenario_from_data, validate_table
from cosim_formation.scenario.schema import Design, Scenario


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    """
    parser.add_argument("scenario", nargs="?", default=None,
                        help="scenario file, or the name of a shipped one (paper-table1), "
                             "whose [design] table changes the paper's design (method, "
                             "leader_method, leader_poles, Q, R, leader_mass, follower_mass, "
                             "g, compensation); default: the paper's design")
    parser.add_argument("--out", type=Path, default=Path("results/analysis"),
                        help="folder for analysis.json and sigma.png "
                             "(default: %(default)s)")
    parser.add_argument("--force", action="store_true",
                        help="replace --out even when it holds the analysis of another "
                             "scenario (the same command replaces its own without it)")


def design_arguments(path: Path) -> dict[str, Any]:
    """The keyword arguments of :func:`~cosim_formation.control.analysis.analyze` for a file.

    Parameters
    ----------
    path : Path
        A scenario file, or a TOML file with only a ``[design]`` table (see the module
        docstring).

    Returns
    -------
    dict
        ``leader_method``, ``leader_poles``, ``Q``, ``R``, ``leader_model``,
        ``follower_model``, and ``compensation`` (the ``[design]`` delay compensation
        mode, which the analysis reports but does not design with).

    Raises
    ------
    ScenarioError
        The file cannot be read, or its ``[design]`` (or, for a whole scenario, any
        table) is invalid; names the file and the key.

    """
    data = read_toml(path)
    if "vehicles" in data:
        design, leader, follower = _scenario_models(data, path=path)
    else:
        design = validate_table(Design, data.get("design", {}), source=str(path),
                                at=("design",))
        if design.method != "paper":
            raise ScenarioError(
                f"{path}: design.method: {design.method!r} designs on the vehicles' plant "
                "FMUs; the file has no [[vehicles]] (allowed without them: 'paper')")
        leader = linear_model(mass=design.leader_mass or PAPER_LEADER_MASS, g=design.g)
        follower = linear_model(mass=design.follower_mass or PAPER_FOLLOWER_MASS, g=design.g)
    Q, R = weights(design)
    return {"leader_method": design.leader_method, "leader_poles": leader_poles(design),
            "Q": Q, "R": R, "leader_model": leader, "follower_model": follower,
            "compensation": design.compensation}


def _scenario_models(data: dict[str, Any], *, path: Path
                     ) -> tuple[Design, LinearModel, LinearModel]:
    scenario = validate_table(Scenario, data, source=str(path))
    plants = {}
    if scenario.design.method == "from-plant":
        plants = scenario_from_data(data, path=path, source=str(path)).plants
    design = scenario.design
    models = DesignModels(design=design, plants=plants)
    leader = models.model(scenario.leader, mass=design.leader_mass or scenario.leader.mass)
    if scenario.followers:
        first = scenario.followers[0]
        follower = models.model(first, mass=design.follower_mass or first.mass)
    else:
        follower = linear_model(mass=design.follower_mass or PAPER_FOLLOWER_MASS, g=design.g)
    return design, leader, follower


def run(args: argparse.Namespace) -> int:
    """Run the analysis, print the report and write the files.

    Parameters
    ----------
    args : argparse.Namespace
        ``scenario`` (path or None) and ``out`` (folder).

    Returns
    -------
    int
        0 on success.

    Raises
    ------
    ScenarioError
        On an invalid scenario file.
    ControlDesignError
        On an ill-posed design.

    """
    if args.scenario is not None:
        args.scenario = resolve_scenario(args.scenario)
    identity = output_identity("analyze", "the paper's design" if args.scenario is None
                               else args.scenario)
    check_output(args.out, folder=True, identity=identity, force=args.force)
    kwargs = design_arguments(args.scenario) if args.scenario is not None else {}
    mode = kwargs.pop("compensation", "none")
    result = analyze(**kwargs)
    data = result.to_dict()
    data["source"] = str(args.scenario) if args.scenario is not None else "paper"
    data["compensation"] = {"mode": mode, **compensation_summary(result.follower)}
    with staged_folder(args.out, identity=identity) as stage:
        write_text_atomically(stage / "analysis.json",
                              json.dumps(data, indent=2, allow_nan=True) + "\n")
        plot_sigma(stage / "sigma.png", open_loop=open_loop_transfer(result.follower),
                   closed_loop=closed_loop_transfers(result.follower)[PAPER_TRANSFER],
                   peak=result.paper_norm)
    print(format_report(data), end="")
    print(f"\nwrote {args.out / 'analysis.json'} and {args.out / 'sigma.png'}")
    return 0
