"""``cosim-formation compare-results``: compare two results in the FMI cross-check form."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``compare-results``."""
    parser.add_argument("result", type=Path, help="result to check: a CSV (first column "
                        "time) or a run's timeseries.csv, .npz or .mat")
    parser.add_argument("reference", type=Path, help="reference result, in any of those "
                        "formats")
    parser.add_argument("--rtol", type=float, default=0.0, help="relative band (default 0)")
    parser.add_argument("--atol", type=float, default=1e-9,
                        help="absolute band (default 1e-9)")
    parser.add_argument("--column", action="append", dest="columns", metavar="NAME[=REF]",
                        help="column to compare, optionally with its name in the reference "
                        "(repeatable; default: the columns the two have in common)")


def run(args: argparse.Namespace) -> int:
    """Print the comparison; exit 0 when within the band, 1 when not."""
    from cosim_formation.ssp.crosscheck import compare_results, read_result_csv

    columns = None
    if args.columns:
        columns = dict(c.split("=", 1) if "=" in c else (c, c) for c in args.columns)
    comparison = compare_results(read_result_csv(args.result), read_result_csv(args.reference),
                                 rtol=args.rtol, atol=args.atol, columns=columns)
    print(comparison)
    return 0 if comparison.passed else 1
