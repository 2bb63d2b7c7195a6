"""``cosim-formation run SCENARIO [--out DIR]``: fly a scenario, write results and figures."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from cosim_formation.atomic import check_output, output_lock
from cosim_formation.atomic import identity as output_identity
from cosim_formation.errors import SimulationError
from cosim_formation.limits import MAX_TIME
from cosim_formation.options import add_fmu_dir, number, show_progress
from cosim_formation.policy import ENGINES, ISOLATIONS, MAX_CALL_TIMEOUT, default_policy
from cosim_formation.resources import resolve_scenario
from cosim_formation.scenario.design_models import METHODS
from cosim_formation.scenario.loader import load_scenario
from cosim_formation.scenario.resources import check_resources
from cosim_formation.scenario.run import run_scenario
from cosim_formation.scenario.swap import (
    check_plants,
    parse_plant_maps,
    parse_plant_options,
    with_design,
    with_options,
    with_plants,
    with_timing,
)


def command_line(args: argparse.Namespace) -> str:
    """The command line that gave ``args``, as a shell would take it.

    :func:`cosim_formation.cli.main` leaves the arguments in ``args._argv``.
    """
    return shlex.join(["cosim-formation", *getattr(args, "_argv", [])])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``run``."""
    parser.add_argument("scenario", help="scenario file (TOML), or the name of a shipped "
                        "one, e.g. paper-table1 ('cosim-formation scenarios' lists them)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default: results/<scenario name>)")
    add_fmu_dir(parser)
    parser.add_argument("--plant", action="append", default=[], metavar="VEHICLE=PATH",
                        help="fly VEHICLE on the plant FMU at PATH (repeatable; any FMU "
                             "that offers the plant interface; default: the scenario's "
                             "plants)")
    parser.add_argument("--plant-map", action="append", default=[], metavar="VEHICLE=TOML",
                        help="the plant mapping of VEHICLE's --plant: its own names, gains "
                             "and offsets (see docs/fmus.md; default: none, the plant "
                             "interface's own names)")
    parser.add_argument("--design", choices=METHODS, default=None,
                        help="design the controllers on eq. (2) ('paper') or on each plant "
                             "FMU linearised about hover ('from-plant'); default: the "
                             "scenario's [design] method")
    parser.add_argument("--stop-time", type=float, default=None, metavar="S",
                        help="fly only up to this time, s (default: the scenario's "
                             "[simulation] stop_time)")
    parser.add_argument("--settle-time", type=number(0.0, MAX_TIME), default=None,
                        metavar="S",
                        help="start the formation-error statistics here, s (default: the "
                             "scenario's [report] settle_time, else 20 s or the end of a "
                             "shorter flight)")
    parser.add_argument("--force", action="store_true",
                        help="replace the results in --out even when they are of another "
                             "scenario or other options (the same command replaces its own "
                             "without it)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (one is shown only when stderr is a terminal)")
    parser.add_argument("--no-figures", action="store_true", help="write no figures")
    parser.add_argument("--animate", action="store_true",
                        help="also write animation.gif (and animation.mp4 when ffmpeg is "
                             "installed): the formation from above and in 3-D, links by "
                             "state; 100 frames, one drawing each, the time it took is printed")
    parser.add_argument("--estimate-error", action="store_true",
                        help="also fly at half the step and write each vehicle's estimated "
                             "position error in summary.json (the link delays must be whole "
                             "numbers of steps)")
    parser.add_argument("--results", choices=["csv", "npz", "mat"], default="csv",
                        help="time series as timeseries.csv (default), as an exact, "
                             "smaller and faster binary timeseries.npz (numpy.load), or as "
                             "timeseries.mat for MATLAB and Octave (one struct per vehicle: "
                             "leader.x)")
    parser.add_argument("--digits", type=int, default=17, metavar="N",
                        help="significant digits of timeseries.csv, 1-17 (default 17: "
                             "float64 read back exactly)")
    parser.add_argument("--isolation", choices=ISOLATIONS, default=None,
                        help="which plant FMUs run in a host process of their own, where a "
                             "crash or a hang fails the run instead of ending this one: "
                             "'foreign' (those cosim-formation did not build), 'all', "
                             "'none'; a vehicle's own isolation key wins (default: the "
                             "scenario's [simulation] isolation, else "
                             "$COSIM_FORMATION_ISOLATION, else foreign)")
    parser.add_argument("--call-timeout", type=number(0.0, MAX_CALL_TIMEOUT, low_open=True),
                        default=None, metavar="S",
                        help="time limit of one FMI call of an isolated plant, s: past it "
                             "the plant's host is killed and the run fails (default: the "
                             "scenario's [simulation] call_timeout, else 60); a vehicle's "
                             "own call_timeout wins")
    parser.add_argument("--engine", choices=ENGINES, default=None,
                        help="step loop: 'compiled' (C forms of the blocks) or 'plain' (every "
                             "block's Python, the reference); default: "
                             "$COSIM_FORMATION_ENGINE, else compiled. summary.json's "
                             "provenance says which ran, block by block")


def overrides(args: argparse.Namespace) -> dict[str, Any]:
    """Option -> value of each option of ``run`` that changes what is flown."""
    given = {"--plant": args.plant, "--plant-map": args.plant_map,
             "--stop-time": args.stop_time, "--settle-time": args.settle_time,
             "--design": args.design, "--isolation": args.isolation,
             "--call-timeout": args.call_timeout}
    return {k: v for k, v in given.items() if v not in (None, [])}


def run(args: argparse.Namespace) -> int:
    """Load, fly and write; raise SimulationError after writing a run that stopped early."""
    given, args.scenario = args.scenario, resolve_scenario(args.scenario)
    out = args.out if args.out is not None else Path("results") / args.scenario.stem
    changes = overrides(args)
    ident = output_identity("run", args.scenario, changes)
    check_output(out, folder=True, identity=ident, force=args.force)
    loaded = with_plants(load_scenario(given, fmu_dirs=args.fmu_dir),
                         parse_plant_options(args.plant), fmu_dirs=args.fmu_dir,
                         maps=parse_plant_maps(args.plant_map))
    loaded = with_timing(loaded, stop_time=args.stop_time, settle_time=args.settle_time)
    loaded = with_options(loaded, {"--isolation": ("simulation.isolation", args.isolation),
                                   "--call-timeout": ("simulation.call_timeout",
                                                      args.call_timeout)})
    loaded = with_design(loaded, args.design)
    check_resources(loaded, out)
    check_plants(loaded)  # every plant's interface, before anything runs or is written
    if args.digits != 17:
        from cosim_formation.results import check_digits

        # a bad value: exit 2, nothing flown or written
        check_digits(args.digits, what=f"{args.scenario}: --digits")
    if args.estimate_error:
        from cosim_formation.scenario.estimate import check_estimable

        check_estimable(loaded)
    with output_lock(out):
        outcome = run_scenario(loaded, out_dir=out,
                               progress=show_progress(no_progress=args.no_progress),
                               figures=not args.no_figures, animate=args.animate,
                               results=args.results,
                               digits=args.digits, estimate_error=args.estimate_error,
                               policy=default_policy().with_engine(args.engine),
                               command=command_line(args), overrides=changes, identity=ident)
    summary = outcome.summary
    if not outcome.complete:
        raise SimulationError(
            f"{args.scenario}: the run stopped at t = {summary['time_reached']} s: "
            f"{outcome.error}\nthe results up to the failure are in {out} "
            "(summary.json says complete: false)")
    lines = [f"{args.scenario}: {summary['steps']} steps in {summary['wall_time']:.3g} s "
             f"({summary['real_time_factor']:.3g} x real time); results in {out}"]
    for name, metrics in summary["followers"].items():
        rms, peak = metrics["rms_after_settle"], metrics["max_after_settle"]
        if rms is None:
            lines.append(f"  {name}: the run ended before the settle time")
            continue
        lines.append(f"  {name}: formation error after {summary['settle_time']:g} s: "
                     f"RMS {rms:.4g} m, max {peak:.4g} m, final "
                     f"{metrics['final_error_norm']:.4g} m")
    for name, est in (summary.get("error_estimate") or {}).get("vehicles", {}).items():
        lines.append(f"  {name}: estimated position error {est['position_error']:.3g} m "
                     f"(t = {est['time']:g} s; flight at h/2)")
    if summary["min_distance"] is not None:
        md = summary["min_distance"]
        lines.append(f"  closest approach: {md['distance']:.4g} m ({' - '.join(md['pair'])}, "
                     f"t = {md['time']:g} s)")
    for r in summary.get("relay_takeover") or []:
        when = "never" if r["time"] is None else f"at {r['time']:g} s"
        lines.append(f"  relay takes over for {r['follower']}: {when} (leader link down "
                     f"{r['down'][0]:g} to {r['down'][1]:g} s)")
    if summary.get("settle_note"):
        lines.append(f"  note: {summary['settle_note']}")
    if outcome.animation_seconds is not None:
        lines.append(f"  animation written in {outcome.animation_seconds:.3g} s")
    lines.append(f"  report: {Path(out) / 'report.html'}")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0
