"""``cosim-formation make-formation``: write the scenario of a formation of N followers."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim_formation.scenario.formations import (
    SHAPES,
    TOPOLOGIES,
    formation_scenario,
    write_scenario,
)
from cosim_formation.scenario.loader import validate


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``make-formation``."""
    parser.add_argument("--shape", choices=SHAPES, default="v", help="geometry (default v)")
    parser.add_argument("--followers", type=int, default=3, help="number of followers (default 3)")
    parser.add_argument("--topology", choices=TOPOLOGIES, default="star",
                        help="links: star from the leader, chain, mesh (default star)")
    parser.add_argument("--relay", choices=("shortest", "newest", "none"), default="shortest",
                        help="relay policy of the channel (default shortest)")
    parser.add_argument("--spacing", type=float, default=0.5, help="spacing, m (default 0.5)")
    parser.add_argument("--delay", type=float, default=0.1,
                        help="link delay per spacing of link length, s (default 0.1)")
    parser.add_argument("--plant", default="LinearHover.fmu",
                        help="plant FMU of every vehicle (default LinearHover.fmu)")
    parser.add_argument("--stop-time", type=float, default=100.0, help="s (default 100)")
    parser.add_argument("--step", type=float, default=0.01, help="s (default 0.01)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the random generators ([simulation] seed; default 0)")
    parser.add_argument("--out", type=Path, required=True, help="scenario file to write")


def run(args: argparse.Namespace) -> int:
    """Build, validate and write the scenario."""
    data = formation_scenario(
        shape=args.shape, followers=args.followers, topology=args.topology,
        spacing=args.spacing, delay=args.delay, relay=args.relay, plant=args.plant,
        stop_time=args.stop_time, step=args.step, seed=args.seed)
    validate(data, source=str(args.out))
    write_scenario(data, args.out)
    sys.stdout.write(f"{args.out}: {args.shape} formation of {args.followers} followers, "
                     f"{len(data['links'])} {args.topology} links\n")
    return 0
