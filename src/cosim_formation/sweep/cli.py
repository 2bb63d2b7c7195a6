"""``cosim-formation sweep CAMPAIGN``: run a Monte-Carlo campaign of scenario runs on Dask."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim_formation.errors import CosimError
from cosim_formation.resources import resolve_scenario
from cosim_formation.sweep.campaign import load_campaign
from cosim_formation.sweep.execute import run_campaign


def _count(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, found {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``sweep``."""
    parser.add_argument("campaign", help="campaign file (TOML), or the name of a shipped "
                        "one, e.g. campaigns/delay-loss-limit")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: results/sweeps/<campaign name>); "
                             "run the same command again to finish an interrupted campaign")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count, default=None,
                       help="worker processes of the local Dask cluster (default: all "
                            "cores; 0: one run after another in this process)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                            "(its workers must see the FMUs at the same paths; default: a local "
                            "cluster)")
    parser.add_argument("--max-runs", type=_count, default=None,
                        help="fly at most this many of the missing runs, then stop (default: "
                             "all of them)")
    parser.add_argument("--fmu-dir", type=Path, action="append", default=None,
                        help="folder to search for plant FMUs (repeatable; default: ./fmus "
                             "and, in a clone, its fmus/)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Load the campaign, fly its missing runs, write the table and the report."""
    args.campaign = resolve_scenario(args.campaign)
    loaded = load_campaign(args.campaign, fmu_dirs=args.fmu_dir)
    out = args.out if args.out is not None else Path("results") / "sweeps" / \
        args.campaign.stem
    result = run_campaign(loaded, out_dir=out, workers=args.workers,
                          scheduler=args.scheduler, progress=not args.no_progress,
                          max_runs=args.max_runs)
    lines = [f"{args.campaign}: {result.executed} runs flown, {result.skipped} already "
             f"recorded, {len(result.records)} of {result.total} in {result.table}"]
    if result.failed:
        lines.append(f"  {result.failed} runs failed (status and error in the table)")
    report = out / "report.html"
    if report.is_file():
        lines.append(f"  report: {report}")
    sys.stdout.write("\n".join(lines) + "\n")
    if not result.complete and args.max_runs is None:
        raise CosimError(f"{args.campaign}: {result.total - len(result.records)} runs are "
                         "missing; run the same command again to fly them")
    return 0
