"""``cosim-formation export-ssp``: the formation of a scenario as an SSP 1.0 package."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cosim_formation.scenario.loader import LoadedScenario


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``export-ssp``."""
    parser.add_argument("scenario", type=Path, help="scenario file (TOML)")
    parser.add_argument("--out", type=Path, metavar="FILE.ssp",
                        help="SSP file to write (default: <scenario name>.ssp here)")
    parser.add_argument("--fmu-dir", type=Path, action="append", default=None,
                        help="folder to search for plant FMUs (repeatable; default: ./fmus "
                             "and the source tree's fmus/)")
    parser.add_argument("--controllers", type=Path, metavar="DIR",
                        help="folder with the controller FMUs (default: ./fmus/controllers, "
                        "then the source tree's; built from the Modelica sources if absent)")
    parser.add_argument("--check", action="store_true",
                        help="then fly the package with our master and the scenario itself, "
                        "and print the largest difference of the vehicles' states")


def run(args: argparse.Namespace) -> int:
    """Write the SSP file and say what it holds; with ``--check``, compare the flights."""
    from cosim_formation.atomic import check_output, output_lock
    from cosim_formation.errors import ExportError
    from cosim_formation.scenario import load_scenario
    from cosim_formation.ssp.controllers import (
        build_controllers,
        default_controller_dirs,
        find_controllers,
    )
    from cosim_formation.ssp.expressible import check_expressible
    from cosim_formation.ssp.package import write_ssp
    from cosim_formation.ssp.system import CONTROLLER_MODELS, formation_system

    out = args.out or Path(f"{args.scenario.stem}.ssp")
    check_output(out, folder=False)
    loaded = load_scenario(args.scenario, fmu_dirs=args.fmu_dir)
    check_expressible(loaded)  # before any FMU is built
    with output_lock(out), tempfile.TemporaryDirectory(prefix="ssp-controllers-") as scratch:
        if args.controllers is not None:
            controllers = find_controllers([args.controllers])
            if controllers is None:
                raise ExportError(f"--controllers {args.controllers}: needs "
                                  f"{[f'{m}.fmu' for m in CONTROLLER_MODELS]} (cosim-formation "
                                  "build-fmus --package Controllers)")
        else:
            controllers = find_controllers(default_controller_dirs()) or \
                build_controllers(scratch)
        system = formation_system(loaded, controllers=controllers)
        write_ssp(system, out)
    print(f"{out}: {len(system.components)} FMU instances, {len(system.connections)} "
          f"connections; step {system.step} s (controllers at {system.base_step} s), "
          f"stop time {system.stop_time} s")
    if args.check:
        print(_check(loaded, out))
    return 0


def _check(loaded: LoadedScenario, path: Path) -> str:
    """Fly the package and the scenario with our master; describe the largest difference."""
    import numpy as np

    from cosim_formation.blocks.units import STATE_NAMES
    from cosim_formation.errors import SimulationError
    from cosim_formation.scenario import fly
    from cosim_formation.ssp.loader import fly_ssp

    record, _, _, error = fly(loaded)
    if error is not None:
        raise SimulationError(f"the scenario's flight failed: {error}")
    h = loaded.scenario.simulation.step
    result = fly_ssp(path, every=2)  # the package's base step is h/2
    worst, where = 0.0, ""
    for v in loaded.scenario.vehicles:
        for s in STATE_NAMES:
            diff = np.abs(result[f"{v.name}_plant.{s}"] - record.signals[f"{v.name}.{s}"])
            if diff.max() >= worst:
                k = int(diff.argmax())
                worst, where = float(diff.max()), f"{v.name}.{s} at t = {k * h:.10g} s"
    return (f"our master, {path.name} against the scenario: largest state difference "
            f"{worst:.3g} ({where}), {len(record)} steps")
