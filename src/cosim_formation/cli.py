"""The ``cosim-formation`` command.

Each sub-command lives in the package that does its job; this module only dispatches.
A sub-command module offers ``add_arguments(parser)`` and ``run(args) -> int``. It is
imported only when its command runs, so a slow import (casadi, fmpy) costs nothing to
the other commands.

User errors (:class:`~cosim_formation.errors.CosimError`) print one clear message on
stderr and exit with status 2; a run that fails part way
(:class:`~cosim_formation.errors.SimulationError`) exits with status 1. No traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from cosim_formation import __version__
from cosim_formation.errors import CosimError, SimulationError

#: command name -> (module that implements it, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "build-fmus": (
        "cosim_formation.export.cli",
        "export the Modelica models (the plants by default) to FMI 2.0 or 3.0 FMUs",
    ),
    "analyze": (
        "cosim_formation.control.cli",
        "design the paper's controllers and print their stability analysis",
    ),
    "fmu": (
        "cosim_formation.fmu.cli",
        "inspect, validate or simulate any FMI 2.0 / 3.0 FMU (Co-Simulation, Model Exchange)",
    ),
    "run": ("cosim_formation.scenario.cli", "fly a formation scenario, write results and figures"),
    "make-formation": ("cosim_formation.scenario.formation_cli",
                       "write the scenario of a V, line or grid of N followers"),
    "fidelity": ("cosim_formation.scenario.fidelity_cli", "fly one scenario on several plants"),
    "sweep": ("cosim_formation.sweep.cli", "run a Monte-Carlo campaign of scenario runs on Dask"),
    "compare-results": ("cosim_formation.ssp.compare_cli", "compare two result CSVs in a band"),
    "export-ssp": ("cosim_formation.ssp.export_cli", "write a formation as an SSP 1.0 package"),
}


def _parser() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser]]:
    parser = argparse.ArgumentParser(
        prog="cosim-formation",
        description="FMI co-simulation of leader-follower quadcopter formation flight.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    subparsers = {}
    for name, (module, help_text) in COMMANDS.items():
        subparsers[name] = sub.add_parser(name, help=help_text, description=help_text)
        subparsers[name].set_defaults(_module=module)
    return parser, subparsers


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        Exit status: 0 on success, 2 on a user error, 1 on a failed run.

    """
    parser, subparsers = _parser()
    args_list = list(sys.argv[1:] if argv is None else argv)
    # Parse the command name first, then let its module add its own arguments.
    known, _ = parser.parse_known_args(args_list[:1] if args_list else args_list)
    module = importlib.import_module(known._module)
    module.add_arguments(subparsers[known.command])
    args = parser.parse_args(args_list)
    try:
        return int(module.run(args))
    except SimulationError as exc:  # the input was fine, the run failed part way
        print(f"cosim-formation {known.command}: run failed: {exc}", file=sys.stderr)
        return 1
    except CosimError as exc:
        print(f"cosim-formation {known.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cosim-formation {known.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
