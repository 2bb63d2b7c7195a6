"""``cosim-formation export-fmu``: the whole scenario as one Co-Simulation FMU."""

from __future__ import annotations

import argparse
from pathlib import Path

from cosim_formation.options import add_fmu_dir


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``export-fmu``."""
    parser.add_argument("scenario", type=Path, help="scenario file (TOML) or shipped name")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="FMI 2.0 or 3.0 Co-Simulation (default: 2)")
    parser.add_argument("--out", type=Path, metavar="FILE.fmu",
                        help="FMU file to write (default: <scenario name>.fmu here)")
    add_fmu_dir(parser)
    parser.add_argument("--force", action="store_true",
                        help="replace --out even when it holds something else (the same "
                             "command replaces its own FMU without it)")


def run(args: argparse.Namespace) -> int:
    """Write the FMU and say what it holds."""
    from cosim_formation.atomic import check_output, output_lock, replacing_file
    from cosim_formation.fmu.description import load_description
    from cosim_formation.resources import resolve_scenario
    from cosim_formation.scenario import load_scenario
    from cosim_formation.single.build import build_scenario_fmu

    path = resolve_scenario(args.scenario)
    out = args.out or Path(f"{path.stem}.fmu")
    check_output(out, folder=False)
    loaded = load_scenario(path, fmu_dirs=args.fmu_dir)
    with output_lock(out), replacing_file(out, force=args.force) as staging:
        build_scenario_fmu(loaded, staging, fmi_version=args.fmi_version)
    md = load_description(str(out))
    causality = [v.causality for v in md.modelVariables]
    experiment = md.defaultExperiment
    print(f"{out}: FMI {args.fmi_version}.0 Co-Simulation, the whole scenario "
          f"{path.name}: {causality.count('parameter')} parameters (the scenario's values as "
          f"defaults), {causality.count('output')} outputs (its signals); default "
          f"experiment to {experiment.stopTime} s in steps of {experiment.stepSize} s; C "
          "sources in sources/")
    return 0
