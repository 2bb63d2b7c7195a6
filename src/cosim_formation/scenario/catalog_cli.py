"""``cosim-formation scenarios``: list the shipped scenarios, or copy one out to edit."""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

from cosim_formation.resources import copy_scenario, shipped_scenarios


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``scenarios``."""
    parser.add_argument("--copy", metavar="NAME", action="append", default=[],
                        help="copy this shipped scenario (a campaign with its base) into "
                             "--to, to edit it (repeatable; default: list them)")
    parser.add_argument("--to", type=Path, default=Path("."), metavar="DIR",
                        help="folder to copy into (default: the current folder)")


def _title(path: Path) -> str:
    with path.open("rb") as handle:
        data = tomllib.load(handle)
    return str(data.get("title", "")) if isinstance(data, dict) else ""


def run(args: argparse.Namespace) -> int:
    """List, or copy."""
    if args.copy:
        for name in args.copy:
            for path in copy_scenario(name, args.to):
                sys.stdout.write(f"{path}\n")
        return 0
    shipped = shipped_scenarios()
    width = max((len(n) for n in shipped), default=0)
    lines = [f"{name:<{width}}  {_title(path)}" for name, path in shipped.items()]
    lines.append("fly one by name: cosim-formation run paper-table1; copy one to edit: "
                 "cosim-formation scenarios --copy paper-table1")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0
