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
    "scenarios": ("cosim_formation.scenario.catalog_cli",
                  "list the shipped scenarios (paper-table1, ...) or copy one out to edit"),
    "make-formation": ("cosim_formation.scenario.formation_cli",
                       "write the scenario of a V, line or grid of N followers"),
    "fidelity": ("cosim_formation.scenario.fidelity_cli", "fly one scenario on several plants"),
    "sweep": ("cosim_formation.sweep.cli", "run a Monte-Carlo campaign of scenario runs on Dask"),
    "compare-results": ("cosim_formation.ssp.compare_cli", "compare two result CSVs in a band"),
    "export-ssp": ("cosim_formation.ssp.export_cli", "write a formation as an SSP 1.0 package"),
}


#: command (or "command action") -> examples shown at the end of its help
EXAMPLES: dict[str, tuple[str, ...]] = {
    "build-fmus": ("cosim-formation build-fmus",
                   "cosim-formation build-fmus --fmi-version 3 --model Nonlinear",
                   "cosim-formation build-fmus --package Controllers"),
    "analyze": ("cosim-formation analyze",
                "cosim-formation analyze scenarios/paper-table1.toml --out results/analysis"),
    "fmu": ("cosim-formation fmu info fmus/LinearHover.fmu",
            "cosim-formation fmu validate fmus/Nonlinear.fmu",
            "cosim-formation fmu simulate fmus/Nonlinear.fmu --stop-time 5 --out nl.csv"),
    "fmu info": ("cosim-formation fmu info fmus/LinearHover.fmu",),
    "fmu validate": ("cosim-formation fmu validate fmus/Nonlinear.fmu",),
    "fmu simulate": ("cosim-formation fmu simulate fmus/Nonlinear.fmu --stop-time 5 "
                     "--start u1=0.5 --out nl.csv",),
    "run": ("cosim-formation run paper-table1",
            "cosim-formation run scenarios/paper-fig8-sine.toml --out results/sine --animate",
            "cosim-formation run paper-table1 --plant follower1=fmus/Nonlinear.fmu "
            "--stop-time 40"),
    "scenarios": ("cosim-formation scenarios",
                  "cosim-formation scenarios --copy paper-table1 --to my-scenarios"),
    "make-formation": ("cosim-formation make-formation --followers 10 --out v10.toml",
                       "cosim-formation make-formation --shape grid --followers 24 "
                       "--topology mesh --out grid.toml"),
    "fidelity": ("cosim-formation fidelity paper-table1",),
    "sweep": ("cosim-formation sweep campaigns/delay-loss-limit --workers 2",
              "cosim-formation sweep my-campaign.toml --scheduler tcp://host:8786"),
    "compare-results": ("cosim-formation compare-results ours.csv theirs.csv --rtol 1e-6",),
    "export-ssp": ("cosim-formation export-ssp scenarios/ssp-formation.toml --out f.ssp "
                   "--check",),
}


def _document(parser: argparse.ArgumentParser, name: str) -> None:
    """Give a parser and its sub-commands' parsers their examples (and descriptions)."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    if name in EXAMPLES:
        parser.epilog = "examples:\n" + "\n".join(f"  {e}" for e in EXAMPLES[name])
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for sub, child in action.choices.items():
                child.description = child.description or helps.get(sub)
                _document(child, f"{name} {sub}")


def command_parser(name: str) -> argparse.ArgumentParser:
    """The whole parser of one command: its module's arguments, examples, descriptions."""
    _, subparsers = _parser()
    module = importlib.import_module(COMMANDS[name][0])
    module.add_arguments(subparsers[name])
    _document(subparsers[name], name)
    return subparsers[name]


def _parser() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser]]:
    parser = argparse.ArgumentParser(
        prog="cosim-formation",
        description="FMI co-simulation of leader-follower quadcopter formation flight.",
        epilog="examples:\n  cosim-formation build-fmus\n  cosim-formation run paper-table1\n"
               "  cosim-formation COMMAND --help",
        formatter_class=argparse.RawDescriptionHelpFormatter,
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
    _document(subparsers[known.command], known.command)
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
