"""``cosim-formation build-fmus``: export the Modelica plant models to FMUs."""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``build-fmus``."""
    parser.add_argument("--out", type=Path, default=Path("fmus"), metavar="DIR",
                        help="folder of the FMUs (default: fmus)")
    parser.add_argument("--model", action="append", dest="models", metavar="NAME",
                        help="model to export, e.g. Nonlinear (repeatable; default: all "
                        "models of QuadcopterFormation.Plants)")
    parser.add_argument("--modelica", type=Path, default=None, metavar="DIR",
                        help="folder with the Modelica package (default: ./modelica)")


def run(args: argparse.Namespace) -> int:
    """Build the FMUs and print one line per FMU."""
    from cosim_formation.export.build import build_fmus

    start = time.perf_counter()
    written = build_fmus(out_dir=args.out, models=args.models, modelica_dir=args.modelica)
    for identifier, path in written.items():
        print(f"{identifier}: {path}")
    print(f"built {len(written)} FMU(s) in {time.perf_counter() - start:.1f} s")
    return 0
