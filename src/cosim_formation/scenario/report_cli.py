"""``cosim-formation report RESULTS``: redraw the figures and report.html of a run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim_formation.atomic import output_lock
from cosim_formation.scenario.redraw import redraw


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``report``."""
    parser.add_argument("results", type=Path,
                        help="a results folder of 'cosim-formation run' (its time series, "
                             "summary.json and scenario.toml)")
    parser.add_argument("--animate", action="store_true",
                        help="also write the animation again (animation.gif, and .mp4 with "
                             "ffmpeg)")


def run(args: argparse.Namespace) -> int:
    """Redraw, and say what was written."""
    with output_lock(args.results):
        written = redraw(args.results, animate=args.animate)
    sys.stdout.write(f"{args.results}: {len(written)} files drawn again; report: "
                     f"{args.results / 'report.html'}\n")
    return 0
