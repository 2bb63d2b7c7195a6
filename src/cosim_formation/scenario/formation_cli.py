"""``cosim-formation make-formation``: write the scenario of a formation of N followers."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim_formation.atomic import check_output, output_lock, replacing_file
from cosim_formation.errors import ScenarioError
from cosim_formation.limits import MAX_FOLLOWERS, MAX_LINKS, MAX_TIME, MIN_STEP
from cosim_formation.options import number, whole
from cosim_formation.scenario.formations import (
    SHAPES,
    TOPOLOGIES,
    formation_scenario,
    link_count,
    write_scenario,
)
from cosim_formation.scenario.loader import validate


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``make-formation``."""
    parser.add_argument("--shape", choices=SHAPES, default="v", help="geometry (default v)")
    parser.add_argument("--followers", type=whole(1, MAX_FOLLOWERS), default=3,
                        help=f"number of followers (1 to {MAX_FOLLOWERS}; default 3)")
    parser.add_argument("--topology", choices=TOPOLOGIES, default="star",
                        help="links: star from the leader, chain, mesh (default star)")
    parser.add_argument("--relay", choices=("shortest", "newest", "none"), default="shortest",
                        help="relay policy of the channel (default shortest)")
    parser.add_argument("--spacing", type=number(0.0, 1e4, low_open=True), default=0.5,
                        help="spacing, m (default 0.5)")
    parser.add_argument("--delay", type=number(0.0, MAX_TIME), default=0.1,
                        help="link delay per spacing of link length, s (default 0.1)")
    parser.add_argument("--plant", default="LinearHover.fmu",
                        help="plant FMU of every vehicle (default LinearHover.fmu)")
    parser.add_argument("--stop-time", type=number(0.0, MAX_TIME, low_open=True),
                        default=100.0, help="s (default 100)")
    parser.add_argument("--step", type=number(MIN_STEP, MAX_TIME), default=0.01,
                        help="s (default 0.01)")
    parser.add_argument("--seed", type=whole(0, 2**63 - 1), default=0,
                        help="seed of the random generators ([simulation] seed; default 0)")
    parser.add_argument("--out", type=Path, required=True, help="scenario file to write")
    parser.add_argument("--force", action="store_true",
                        help="replace --out even when it holds something else (the same "
                             "command replaces its own file without it)")


def run(args: argparse.Namespace) -> int:
    """Build, validate and write the scenario."""
    check_output(args.out, folder=False)
    links = link_count(args.topology, args.followers)
    if links > MAX_LINKS:
        raise ScenarioError(f"--followers {args.followers} --topology {args.topology}: "
                            f"{links} links (allowed: at most {MAX_LINKS})")
    data = formation_scenario(
        shape=args.shape, followers=args.followers, topology=args.topology,
        spacing=args.spacing, delay=args.delay, relay=args.relay, plant=args.plant,
        stop_time=args.stop_time, step=args.step, seed=args.seed)
    validate(data, source=str(args.out))
    with output_lock(args.out), replacing_file(args.out, force=args.force) as staging:
        write_scenario(data, staging)
    sys.stdout.write(f"{args.out}: {args.shape} formation of {args.followers} followers, "
                     f"{len(data['links'])} {args.topology} links\n")
    return 0
