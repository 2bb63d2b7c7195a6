"""``cosim-formation analyze [SCENARIO] [--out DIR]``: design and stability analysis."""

from __future__ import annotations

import argparse
from pathlib import Path

from cosim_formation.atomic import check_output, staged_folder
from cosim_formation.control.analysis import (
    PAPER_TRANSFER,
    analyze,
    closed_loop_transfers,
    open_loop_transfer,
)
from cosim_formation.control.design_file import load_design
from cosim_formation.control.plot import plot_sigma
from cosim_formation.control.report import format_report, write_json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    """
    parser.add_argument("scenario", nargs="?", type=Path, default=None,
                        help="TOML file whose [design] table changes the paper's design "
                             "(leader_poles, Q, R, leader_mass, follower_mass, g)")
    parser.add_argument("--out", type=Path, default=Path("results/analysis"),
                        help="folder for analysis.json and sigma.png "
                             "(default: %(default)s)")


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
    check_output(args.out, folder=True)
    kwargs = load_design(args.scenario) if args.scenario is not None else {}
    result = analyze(**kwargs)
    data = result.to_dict()
    data["source"] = str(args.scenario) if args.scenario is not None else "paper"
    with staged_folder(args.out) as stage:
        write_json(stage / "analysis.json", data)
        plot_sigma(stage / "sigma.png", open_loop=open_loop_transfer(result.follower),
                   closed_loop=closed_loop_transfers(result.follower)[PAPER_TRANSFER],
                   peak=result.paper_norm)
    print(format_report(data), end="")
    print(f"\nwrote {args.out / 'analysis.json'} and {args.out / 'sigma.png'}")
    return 0
