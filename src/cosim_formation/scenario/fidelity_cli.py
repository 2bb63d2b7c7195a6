"""``cosim-formation fidelity SCENARIO [--out DIR]``: one scenario on several plants."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim_formation.atomic import check_output, output_lock
from cosim_formation.atomic import identity as output_identity
from cosim_formation.errors import SimulationError
from cosim_formation.options import add_fmu_dir, show_progress
from cosim_formation.resources import resolve_scenario
from cosim_formation.scenario.design_models import METHODS
from cosim_formation.scenario.fidelity import PLANTS, run_study, swapped
from cosim_formation.scenario.loader import load_scenario
from cosim_formation.scenario.resources import check_resources
from cosim_formation.scenario.swap import parse_plant_maps, parse_plant_options, with_design


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``fidelity``."""
    parser.add_argument("scenario", help="scenario file (TOML), or the name of a shipped "
                        "one, e.g. paper-table1")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: results/<scenario name>-fidelity)")
    parser.add_argument("--plant", action="append", default=[], metavar="LABEL=PATH",
                        help="a plant of the study (repeatable; default: "
                             f"{', '.join(f'{p}={p}.fmu' for p in PLANTS)})")
    parser.add_argument("--plant-map", action="append", default=[], metavar="LABEL=TOML",
                        help="the plant mapping of plant LABEL: its own names, gains and "
                             "offsets (see docs/fmus.md; default: none)")
    parser.add_argument("--design", choices=METHODS, default=None,
                        help="design method (default: the scenario's [design] method)")
    add_fmu_dir(parser)
    parser.add_argument("--figures", action="store_true",
                        help="also write each run's own figures")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (one is shown only when stderr is a terminal)")
    parser.add_argument("--force", action="store_true",
                        help="replace --out even when it holds another study (the same "
                             "command replaces its own without it)")


def run(args: argparse.Namespace) -> int:
    """Check every plant, fly the scenario on each, write the comparison."""
    args.scenario = resolve_scenario(args.scenario)
    out = args.out if args.out is not None else Path("results") / f"{args.scenario.stem}-fidelity"
    identity = output_identity("fidelity", args.scenario, {
        "--plant": args.plant, "--plant-map": args.plant_map, "--design": args.design})
    check_output(out, folder=True, identity=identity, force=args.force)
    loaded = load_scenario(args.scenario, fmu_dirs=args.fmu_dir)
    loaded = with_design(loaded, args.design)
    plants = parse_plant_options(args.plant) or {p: f"{p}.fmu" for p in PLANTS}
    cases = swapped(loaded, plants, fmu_dirs=args.fmu_dir,
                    maps=parse_plant_maps(args.plant_map))
    for case in cases.values():
        check_resources(case, out)
    with output_lock(out):
        study = run_study(cases, out_dir=out, figures=args.figures,
                          progress=show_progress(no_progress=args.no_progress),
                          identity=identity)
    s = study.summary
    lines = [f"{args.scenario}: {len(cases)} plants, design {s['design']!r}; results in {out}"]
    for label, plant in s["plants"].items():
        errors = ", ".join(f"{f} RMS {m['rms_after_settle']:.4g} m max "
                           f"{m['max_after_settle']:.4g} m"
                           for f, m in plant["followers"].items()
                           if m["rms_after_settle"] is not None)
        lines.append(f"  {label}: formation error after {s['settle_time']:g} s: {errors}")
    for pair, diff in s["differences"].items():
        worst = max(((v, d) for v, d in diff["position"].items() if d["max"] is not None),
                    key=lambda item: item[1]["max"], default=None)
        if worst is not None:
            lines.append(f"  {pair}: largest position difference {worst[1]['max']:.4g} m "
                         f"({worst[0]}, t = {worst[1]['time']:g} s)")
    sys.stdout.write("\n".join(lines) + "\n")
    failed = [label for label, p in s["plants"].items() if not p["complete"]]
    if failed:
        raise SimulationError(f"{args.scenario}: the runs on {failed} stopped part way "
                              f"(see {out}/<plant>/summary.json)")
    return 0
