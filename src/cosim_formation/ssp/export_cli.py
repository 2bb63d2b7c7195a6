"""``cosim-formation export-ssp``: the formation of a scenario as an SSP 1.0 package."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``export-ssp``."""
    parser.add_argument("scenario", type=Path, help="scenario file (TOML)")
    parser.add_argument("--out", type=Path, metavar="FILE.ssp",
                        help="SSP file to write (default: <scenario name>.ssp here)")
    parser.add_argument("--controllers", type=Path, metavar="DIR",
                        help="folder with the controller FMUs (default: ./fmus/controllers, "
                        "then the source tree's; built from the Modelica sources if absent)")


def run(args: argparse.Namespace) -> int:
    """Write the SSP file and say what it holds."""
    from cosim_formation.scenario import load_scenario
    from cosim_formation.ssp.controllers import (
        build_controllers,
        default_controller_dirs,
        find_controllers,
    )
    from cosim_formation.ssp.expressible import check_expressible
    from cosim_formation.ssp.package import write_ssp
    from cosim_formation.ssp.system import formation_system

    loaded = load_scenario(args.scenario)
    check_expressible(loaded)  # before any FMU is built
    out = args.out or Path(f"{args.scenario.stem}.ssp")
    dirs = [args.controllers] if args.controllers else default_controller_dirs()
    with tempfile.TemporaryDirectory(prefix="ssp-controllers-") as scratch:
        controllers = find_controllers(dirs) or build_controllers(scratch)
        system = formation_system(loaded, controllers=controllers)
        write_ssp(system, out)
    print(f"{out}: {len(system.components)} FMU instances, {len(system.connections)} "
          f"connections; step {system.step} s (controllers at {system.base_step} s), "
          f"stop time {system.stop_time} s")
    return 0
