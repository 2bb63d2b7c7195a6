"""``cosim-formation convergence SCENARIO --steps H ...``: error against the macro step.

Writes into the output folder ``convergence.csv`` (one row per algorithm and step),
``convergence.json`` (the same with the observed orders and the step that brings the
error under ``--target``) and ``convergence.png`` (log-log, error against h).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cosim_formation.accuracy.convergence import (
    figure,
    run_study,
    step_for,
    table_text,
)
from cosim_formation.accuracy.reference import PLANTS
from cosim_formation.atomic import check_output, staged_folder
from cosim_formation.atomic import identity as output_identity
from cosim_formation.errors import ScenarioError
from cosim_formation.master.simulation import ALGORITHMS
from cosim_formation.options import add_fmu_dir
from cosim_formation.scenario.loader import load_scenario
from cosim_formation.scenario.swap import check_plants

FILES = ("convergence.csv", "convergence.json", "convergence.png")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``convergence``."""
    parser.add_argument("scenario", help="scenario file (TOML), or the name of a shipped "
                        "one, e.g. paper-table1")
    parser.add_argument("--steps", type=float, nargs="+", required=True, metavar="H",
                        help="macro steps in s (at least two; each divides every link "
                             "delay and is a multiple of the finest), e.g. 0.02 0.01 0.005")
    parser.add_argument("--algorithm", nargs="+", choices=ALGORITHMS, default=["jacobi"],
                        help="master algorithms to study (default: jacobi)")
    parser.add_argument("--stop-time", type=float, default=None,
                        help="fly only up to this time, s (default: the scenario's)")
    parser.add_argument("--reference-plant", choices=PLANTS, default=None,
                        help="plant equations of the continuous reference (default: from "
                             "the vehicles' FMUs, LinearHover or Nonlinear)")
    parser.add_argument("--target", type=float, default=1e-3,
                        help="error to reach, m: the study names the step that reaches it "
                             "(default: 0.001)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: results/<scenario name>-convergence)")
    add_fmu_dir(parser)
    parser.add_argument("--force", action="store_true",
                        help="replace --out even when it holds another study (the same "
                             "command replaces its own without it)")


def run(args: argparse.Namespace) -> int:
    """Run the study and write its files."""
    if any(not (h > 0.0) for h in args.steps):
        raise ScenarioError(f"--steps: every step must be a positive number of s, got "
                            f"{args.steps}")
    if not args.target > 0.0:
        raise ScenarioError(f"--target: must be a positive length in m, got {args.target}")
    loaded = load_scenario(args.scenario, fmu_dirs=args.fmu_dir)
    args.scenario = loaded.path
    out = args.out if args.out is not None else Path("results") / (
        args.scenario.stem + "-convergence")
    identity = output_identity("convergence", loaded.path, {
        "--steps": args.steps, "--algorithm": args.algorithm, "--stop-time": args.stop_time,
        "--reference-plant": args.reference_plant})
    check_output(out, folder=True, identity=identity, force=args.force)
    check_plants(loaded)
    study = run_study(loaded, steps=args.steps, algorithms=args.algorithm,
                      plant=args.reference_plant, stop_time=args.stop_time)
    data = study.to_json()
    data["target"] = {a: step_for(study, a, target=args.target) for a in study.orders}
    with staged_folder(out, identity=identity) as stage:  # the three files replace out whole
        (stage / FILES[0]).write_text(table_text(study), encoding="utf-8")
        (stage / FILES[1]).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        figure(study, stage / FILES[2])
    lines = [f"{args.scenario}: {study.plant} reference, {study.stop_time:g} s; "
             f"results in {out}"]
    for r in study.rows:
        order = "" if r.order_reference is None else f", order {r.order_reference:.3f}"
        lines.append(f"  {r.algorithm:12s} h = {r.step:<8g} error {r.error_reference:.4g} m "
                     f"({r.vehicle_reference}, t = {r.time_reference:g} s){order}")
    for a, target in data["target"].items():
        studied, guess = target["studied"], target["extrapolated"]
        lines.append(f"  {a}: observed order {target['observed_order']:.3f}; error < "
                     f"{args.target:g} m from h = "
                     f"{'(none studied)' if studied is None else f'{studied:g} s'}, "
                     f"extrapolated h = "
                     f"{'(no convergence)' if guess is None else f'{guess:.4g} s'}")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0

