"""``cosim-formation export-ssp``: a whole scenario as an SSP 1.0 package of FMUs."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from cosim_formation.options import add_fmu_dir

if TYPE_CHECKING:
    from cosim_formation.scenario.loader import LoadedScenario
    from cosim_formation.ssp.system import SystemSpec


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``export-ssp``."""
    parser.add_argument("scenario", help="scenario file (TOML), or the name of a shipped "
                        "one, e.g. ssp-formation")
    parser.add_argument("--out", type=Path, metavar="FILE.ssp",
                        help="SSP file to write (default: <scenario name>.ssp here)")
    add_fmu_dir(parser)
    parser.add_argument("--controllers", type=Path, metavar="DIR",
                        help="carry the controller FMUs of this folder as they are, their "
                        "gains only in the .ssv files (default: built from the Modelica "
                        "library with each controller's gains as its defaults)")
    parser.add_argument("--force", action="store_true",
                        help="replace --out even when it holds something else (the same "
                             "command replaces its own package without it)")
    parser.add_argument("--check", action="store_true",
                        help="then fly the package with our master and the scenario itself, "
                        "and print the largest difference over every signal the package has")


def run(args: argparse.Namespace) -> int:
    """Write the SSP file and say what it holds; with ``--check``, compare the flights."""
    from cosim_formation.atomic import check_output, output_lock, replacing_file
    from cosim_formation.blocks.controllers import CONTROLLER_MODELS
    from cosim_formation.errors import ExportError
    from cosim_formation.resources import resolve_scenario
    from cosim_formation.scenario import load_scenario
    from cosim_formation.ssp.expressible import check_expressible
    from cosim_formation.ssp.fmus import PackageFmus
    from cosim_formation.ssp.package import write_ssp
    from cosim_formation.ssp.system import formation_system

    args.scenario = resolve_scenario(args.scenario)
    out = args.out or Path(f"{args.scenario.stem}.ssp")
    check_output(out, folder=False)
    loaded = load_scenario(args.scenario, fmu_dirs=args.fmu_dir)
    check_expressible(loaded)  # before any FMU is built
    controllers = None
    if args.controllers is not None:
        # the Controllers package's models, carried as they are instead of built
        controllers = {m: args.controllers / f"{m}.fmu" for m in CONTROLLER_MODELS}
        if not all(p.is_file() for p in controllers.values()):
            raise ExportError(f"--controllers {args.controllers}: needs "
                              f"{[f'{m}.fmu' for m in CONTROLLER_MODELS]} "
                              "(cosim-formation build-fmus --package Controllers)")
    fmus = PackageFmus(controllers=controllers)
    try:
        with output_lock(out):
            system = formation_system(loaded, fmus=fmus)
            with replacing_file(out, force=args.force) as staging:
                write_ssp(system, staging)
    finally:
        fmus.close()
    print(f"{out}: {len(system.components)} FMU instances, {len(system.connections)} "
          f"connections; step size hints {system.step} s, base step {system.base_step:.10g} s "
          f"({system.sub_steps} per step; largest feedthrough depth "
          f"{max(system.depths.values(), default=0)}), "
          f"stop time {system.stop_time} s")
    note = fmus.note()
    print(note if note is not None else "every FMU carries its component's values as its "
          "own defaults (and the .ssv files repeat them)")
    if args.check:
        print(_check(loaded, out, system))
    return 0


def _check(loaded: LoadedScenario, path: Path, system: SystemSpec) -> str:
    """Fly the package and the scenario with our master; describe the largest difference."""
    from cosim_formation.errors import SimulationError
    from cosim_formation.fmu.description import port_name
    from cosim_formation.scenario.flying import fly
    from cosim_formation.ssp.compare import largest_difference
    from cosim_formation.ssp.loader import fly_ssp

    record, _, _, error = fly(loaded)
    if error is not None:
        raise SimulationError(f"the scenario's flight failed: {error}")
    result = fly_ssp(path, every=system.sub_steps)
    worst = largest_difference(system, record,
                               lambda comp, var: result[f"{comp}.{port_name(var)}"])
    return (f"our master, {path.name} against the scenario: largest difference "
            f"{worst.error:.3g} ({worst.signal} at t = {worst.time:.10g} s) over "
            f"{len(system.signals)} signals, {len(record)} steps")
