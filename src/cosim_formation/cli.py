"""The ``cosim-formation`` command.

Each sub-command lives in the package that does its job; this module only dispatches.
A sub-command module offers ``add_arguments(parser)`` and ``run(args) -> int``. It is
imported only when its command runs, so a slow import (casadi, fmpy) costs nothing to
the other commands.

Exit status, the same for every command, and never a traceback:

- 0: done;
- 1: a run failed part way (:class:`~cosim_formation.errors.SimulationError`): what it
  recorded up to the failure is written, marked incomplete;
- 2: an input or environment problem (:class:`~cosim_formation.errors.CosimError`, a file
  system error, a file that cannot be decoded, a wrong option): one message on stderr,
  nothing written;
- 130: interrupted (SIGINT, SIGTERM, SIGHUP, or SIGPIPE / a closed pipe on the output, as
  in ``... | head``): the previous results are left as they were.

The signal handlers are installed when this module is imported, before any other module of
the package (numpy, fmpy, matplotlib load later, inside :func:`main`).
"""

from __future__ import annotations

import os
import signal
import sys


class Interrupted(BaseException):
    """SIGTERM, SIGHUP or SIGPIPE arrived (SIGINT raises KeyboardInterrupt)."""


#: the signals received by the handlers, in order (a signal that arrives inside an import
#: or a library call may come out as another exception; this says it was a signal)
RECEIVED: list[str] = []


def _interrupt(signum: int, frame: object) -> None:
    RECEIVED.append(signal.Signals(signum).name)
    raise Interrupted(RECEIVED[-1])


def _keyboard(signum: int, frame: object) -> None:
    RECEIVED.append("SIGINT")
    raise KeyboardInterrupt


def install_signal_handlers() -> None:
    """SIGINT raises KeyboardInterrupt; SIGTERM, SIGHUP and SIGPIPE raise Interrupted."""
    signal.signal(signal.SIGINT, _keyboard)
    for name in ("SIGTERM", "SIGHUP", "SIGPIPE"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), _interrupt)


def _entry_point() -> bool:
    return __name__ == "__main__" or sys.argv[0].endswith(("/cosim-formation",
                                                           "cosim-formation"))


if _entry_point():  # as a command, not when imported by a program or a test
    install_signal_handlers()

try:  # a signal while these load: leave quietly as well
    import argparse
    import contextlib
    import errno
    import importlib
    from collections.abc import Sequence

    from cosim_formation import __version__
    from cosim_formation.errors import CosimError, SimulationError
except (KeyboardInterrupt, Interrupted):
    if not _entry_point():
        raise
    os.write(2, b"cosim-formation: interrupted while starting\n")
    os._exit(130)

#: exit statuses
EXIT_DONE, EXIT_FAILED, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
#: the marker of an error the package did not expect (a bug; still no traceback)
UNEXPECTED = "unexpected error"

#: command name -> (module that implements it, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "build-fmus": (
        "cosim_formation.export.cli",
        "export the Modelica models (the plants by default) to FMI 2.0 or 3.0 FMUs",
    ),
    "analyze": (
        "cosim_formation.scenario.analyze_cli",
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
    "export-ssp": ("cosim_formation.ssp.export_cli", "a scenario as an SSP 1.0 package of FMUs"),
}
COMMANDS["convergence"] = ("cosim_formation.accuracy.cli",
                           "error against the continuous loop for several macro steps")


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
    "convergence": ("cosim-formation convergence scenarios/paper-table1.toml --steps 0.02 0.01",
                    "cosim-formation convergence scenarios/paper-table1.toml --steps 0.02 0.01 "
                    "0.005 --algorithm jacobi gauss-seidel --stop-time 40"),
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
        Exit status: 0 done, 1 a run failed part way, 2 an input or environment problem,
        130 interrupted (see the module docstring). Wrong options, ``--help`` and
        ``--version`` raise argparse's SystemExit (status 2 or 0).

    """
    cwd = os.getcwd()
    try:
        return _main(argv)
    finally:
        _restore_cwd(cwd)


def _restore_cwd(cwd: str) -> None:
    """Go back to ``cwd``: fmpy leaves an FMU's binary folder as cwd when loading fails."""
    try:
        if os.getcwd() == cwd:
            return
    except OSError:  # the folder it left us in is gone
        pass
    with contextlib.suppress(OSError):
        os.chdir(cwd)


def _main(argv: Sequence[str] | None) -> int:
    name = "cosim-formation"
    try:
        parser, subparsers = _parser()
        args_list = list(sys.argv[1:] if argv is None else argv)
        # Parse the command name first, then let its module add its own arguments.
        known, _ = parser.parse_known_args(args_list[:1] if args_list else args_list)
        name = f"cosim-formation {known.command}"
        module = importlib.import_module(known._module)
        module.add_arguments(subparsers[known.command])
        _document(subparsers[known.command], known.command)
        args = parser.parse_args(args_list)
        return int(module.run(args))
    except SystemExit:  # argparse: --help, --version (0) or a wrong option (2)
        raise
    except SimulationError as exc:  # the input was fine, the run failed part way
        return _say(f"{name}: run failed: {exc}", EXIT_FAILED)
    except CosimError as exc:
        return _say(f"{name}: error: {exc}", EXIT_INPUT)
    except (KeyboardInterrupt, Interrupted) as exc:
        why = "SIGINT" if isinstance(exc, KeyboardInterrupt) else str(exc)
        if why == "SIGPIPE":
            return _quiet_pipe()
        return _say(f"{name}: interrupted ({why}); earlier results are left as they were",
                    EXIT_INTERRUPTED)
    except BrokenPipeError:
        return _quiet_pipe()
    except OSError as exc:
        if exc.errno == errno.EPIPE:
            return _quiet_pipe()
        where = f" {exc.filename}" if exc.filename else ""
        return _say(f"{name}: error:{where}: {exc.strerror or exc}", EXIT_INPUT)
    except UnicodeError as exc:
        return _say(f"{name}: error: a file is not text (UTF-8): {exc}", EXIT_INPUT)
    except MemoryError:
        return _say(f"{name}: error: out of memory (reduce the run or its recording)",
                    EXIT_INPUT)
    except Exception as exc:  # a bug: still one line, no traceback
        return _say(f"{name}: error: {UNEXPECTED}: {type(exc).__name__}: {exc}", EXIT_INPUT)


def _say(message: str, code: int) -> int:
    if RECEIVED and code != EXIT_INTERRUPTED:
        # the error is what the signal left behind (an ImportError of the import it
        # interrupted, a library's wrapped exception): report the signal instead
        if RECEIVED[0] == "SIGPIPE":
            return _quiet_pipe()
        command = message.partition(": ")[0]
        message = (f"{command}: interrupted ({RECEIVED[0]}); earlier results are left as "
                   "they were")
        code = EXIT_INTERRUPTED
    with contextlib.suppress(OSError, ValueError):
        print(message, file=sys.stderr)
    return code


def _quiet_pipe() -> int:
    """The reader of our output went away: stop quietly (no flush error at exit)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
    return EXIT_INTERRUPTED


def console() -> None:
    """The console entry point: :func:`main`, then exit with its status.

    The output is flushed here, so that a closed pipe is seen while the handlers still
    run; an interrupted command leaves through :func:`os._exit` (no interpreter shut-down
    that a second signal could interrupt).
    """
    install_signal_handlers()
    try:
        code = main()
        sys.stdout.flush()
    except (KeyboardInterrupt, Interrupted):
        code = EXIT_INTERRUPTED
    except OSError:
        code = _quiet_pipe()
    if code == EXIT_INTERRUPTED:
        with contextlib.suppress(OSError, ValueError):
            sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    console()
