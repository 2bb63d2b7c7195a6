"""``cosim-formation build-fmus``: export the Modelica plant models to FMUs."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

#: default folder of the FMUs per FMI version, so that FMI 2.0 and 3.0 FMUs can coexist
DEFAULT_OUT = {2: Path("fmus"), 3: Path("fmus") / "fmi3"}
#: the Modelica library's top package; ``--package`` names one of its sub-packages
TOP_PACKAGE = "QuadcopterFormation"


def default_out(fmi_version: int, package: str) -> Path:
    """``fmus`` / ``fmus/fmi3`` for the plants, with ``/controllers`` etc. for another package."""
    folder = DEFAULT_OUT[fmi_version]
    return folder if package == "Plants" else folder / package.lower()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``build-fmus``."""
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="folder of the FMUs (default: fmus for FMI 2.0, fmus/fmi3 for "
                        "FMI 3.0; a sub-folder named after the package for other packages, "
                        "e.g. fmus/controllers)")
    parser.add_argument("--model", action="append", dest="models", metavar="NAME",
                        help="model to export, e.g. Nonlinear (repeatable; default: all "
                        "models of the package)")
    parser.add_argument("--package", default="Plants", metavar="NAME",
                        help="package of QuadcopterFormation whose models to export: Plants "
                        "(default) or Controllers")
    parser.add_argument("--modelica", type=Path, default=None, metavar="DIR",
                        help="folder with the Modelica package (default: ./modelica)")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="FMI version of the FMUs (default: 2)")


def run(args: argparse.Namespace) -> int:
    """Build the FMUs and print one line per FMU."""
    from cosim_formation.export.build import build_fmus

    start = time.perf_counter()
    out = args.out if args.out is not None else default_out(args.fmi_version, args.package)
    written = build_fmus(out_dir=out, models=args.models, modelica_dir=args.modelica,
                         fmi_version=args.fmi_version,
                         package=f"{TOP_PACKAGE}.{args.package}")
    for identifier, path in written.items():
        print(f"{identifier}: {path}")
    print(f"built {len(written)} FMU(s) in {time.perf_counter() - start:.1f} s")
    return 0
