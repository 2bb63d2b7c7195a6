"""The ``cosim-formation`` command.

Each sub-command lives in the package that does its job; this module only dispatches.
A sub-command module offers ``add_arguments(parser)`` and ``run(args) -> int``. It is
imported only when its command runs, so a slow import (casadi, fmpy) costs nothing to
the other commands.

Exit status, the same for every command:

- 0: done;
- 1: a run failed part way (:class:`~cosim_formation.errors.SimulationError`): what it
  recorded up to the failure is written, marked incomplete;
- 2: an input or environment problem (:class:`~cosim_formation.errors.CosimError`, a file
  system error, a file that cannot be decoded, a wrong option): one message on stderr,
  nothing written;
- 70 (``EX_SOFTWARE``): an error the package did not expect, a bug: one line on stderr
  names the exception and the file its traceback was written to, in ``crashes/`` of the
  cache folder (:mod:`cosim_formation.cachedir`), or in the system's temporary folder when
  the cache is off or cannot be written. With ``--debug`` (before the command name or
  among its options) the traceback goes to stderr instead;
- 128 + the signal: interrupted, the previous results left as they were: 130 SIGINT
  (Ctrl-C), 143 SIGTERM, 129 SIGHUP, 141 SIGPIPE or a closed pipe on the output (as in
  ``... | head``; that one ends without a message, as a program killed by SIGPIPE does).

No other error shows a traceback. The signal handlers are installed when this module is
imported as the command, before any other module of the package (numpy, fmpy, matplotlib
load later, inside :func:`main`).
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
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Interrupted(RECEIVED[-1])


def signal_status(name: str) -> int:
    """The exit status of a command that signal ``name`` ended: 128 + its number.

    SIGINT 130, SIGHUP 129, SIGPIPE 141, SIGTERM 143 (as a shell reports a program that the
    signal killed); 130 for a name this system does not know.
    """
    return 128 + int(signal.Signals.__members__.get(name, signal.SIGINT))


def install_signal_handlers() -> None:
    """SIGINT raises KeyboardInterrupt; SIGTERM, SIGHUP and SIGPIPE raise Interrupted."""
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGPIPE"):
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
    import time
    from collections.abc import Sequence
    from pathlib import Path

    from cosim_formation import __version__
    from cosim_formation.errors import CosimError, SimulationError
except (KeyboardInterrupt, Interrupted):
    if not _entry_point():
        raise
    os.write(2, b"cosim-formation: interrupted while starting\n")
    os._exit(signal_status(RECEIVED[0] if RECEIVED else "SIGINT"))

#: exit statuses; a signal ends a command with :func:`signal_status` (SIGINT: 130)
EXIT_DONE, EXIT_FAILED, EXIT_INPUT, EXIT_BUG = 0, 1, 2, 70
#: SIGINT's and SIGPIPE's (a closed pipe on the output) statuses, 128 + the signal
EXIT_INTERRUPTED, EXIT_PIPE = 130, 141
#: the marker of an error the package did not expect (a bug): exit 70
UNEXPECTED = "unexpected error"
#: the option that prints the traceback of an unexpected error instead of writing a file
DEBUG = "--debug"
DEBUG_HELP = ("an unexpected error (a bug, exit 70) prints its traceback on stderr "
              "instead of writing it to a file")
#: the folder of the cache folder that holds the tracebacks of unexpected errors
CRASHES = "crashes"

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
        "inspect, validate or simulate any FMI 2.0 / 3.0 FMU (Co-Simulation, Model "
        "Exchange), or write a plant map for it",
    ),
    "run": ("cosim_formation.scenario.cli", "fly a formation scenario, write results and figures"),
    "report": ("cosim_formation.scenario.redraw",
               "redraw the figures and report.html of a results folder (nothing is flown)"),
    "scenarios": ("cosim_formation.scenario.catalog_cli",
                  "list the shipped scenarios (paper-table1, ...) or copy one out to edit"),
    "make-formation": ("cosim_formation.scenario.formation_cli",
                       "write the scenario of a V, line or grid of N followers"),
    "fidelity": ("cosim_formation.scenario.fidelity_cli", "fly one scenario on several plants"),
    "sweep": ("cosim_formation.sweep.cli", "run a Monte-Carlo campaign of scenario runs on Dask"),
    "compare-results": ("cosim_formation.ssp.compare_cli",
                        "compare two results (CSV, NPZ or MAT) in a band"),
    "export-ssp": ("cosim_formation.ssp.export_cli", "a scenario as an SSP 1.0 package of FMUs"),
    "export-fmu": ("cosim_formation.single.cli",
                   "the whole scenario as one FMI 2.0 / 3.0 Co-Simulation FMU"),
}
COMMANDS["convergence"] = ("cosim_formation.accuracy.cli",
                           "error against the continuous loop for several macro steps")


#: command (or "command action") -> examples shown at the end of its help. Each works as
#: written from an empty folder with the package installed, in the order of
#: :data:`EXAMPLE_ORDER` (the FMUs built first); one that needs what the user brings says so
#: after ``#`` (tests/test_wheel.py runs the others).
EXAMPLES: dict[str, tuple[str, ...]] = {
    "build-fmus": ("cosim-formation build-fmus",
                   "cosim-formation build-fmus --fmi-version 3 --model Nonlinear --out fmus3",
                   "cosim-formation build-fmus --package Controllers"),
    "analyze": ("cosim-formation analyze",
                "cosim-formation analyze paper-table1 --out results/analysis-table1"),
    "fmu": ("cosim-formation fmu info fmus/LinearHover.fmu",
            "cosim-formation fmu validate fmus/Nonlinear.fmu",
            "cosim-formation fmu simulate fmus/Nonlinear.fmu --stop-time 5 --out nl.csv",
            "cosim-formation fmu plant-map fmus/HighFidelity.fmu"),
    "fmu info": ("cosim-formation fmu info fmus/LinearHover.fmu",),
    "fmu validate": ("cosim-formation fmu validate fmus/Nonlinear.fmu",),
    "fmu simulate": ("cosim-formation fmu simulate fmus/Nonlinear.fmu --stop-time 5 "
                     "--start u1=0.5 --out nl-u1.csv",),
    "fmu plant-map": ("cosim-formation fmu plant-map fmus/HighFidelity.fmu --out hf-map.toml",),
    "run": ("cosim-formation run paper-table1",
            "cosim-formation run paper-fig8-sine --out results/sine --animate",
            "cosim-formation run paper-table1 --plant follower1=fmus/Nonlinear.fmu "
            "--stop-time 40 --out results/table1-nonlinear",
            "cosim-formation run paper-table1 --stop-time 40 --results mat --no-figures "
            "--out results/table1-mat",
            "cosim-formation run paper-table1 --stop-time 5 --settle-time 2 --no-figures "
            "--out results/table1-short"),
    "report": ("cosim-formation report results/paper-table1",),
    "scenarios": ("cosim-formation scenarios",
                  "cosim-formation scenarios --copy paper-table1 --to my-scenarios"),
    "make-formation": ("cosim-formation make-formation --followers 10 --out v10.toml",
                       "cosim-formation make-formation --shape grid --followers 24 "
                       "--topology mesh --out grid.toml"),
    "fidelity": ("cosim-formation fidelity paper-table1",),
    "sweep": ("cosim-formation sweep campaigns/delay-loss-limit --workers 0 --max-runs 3",
              "cosim-formation sweep campaigns/delay-loss-limit --fly 3",
              "cosim-formation sweep my-campaign.toml --scheduler tcp://host:8786  "
              "# needs your campaign file and a running Dask scheduler"),
    "compare-results": ("cosim-formation compare-results results/table1-mat/timeseries.mat "
                        "results/paper-table1/timeseries.csv --rtol 1e-6",),
    "convergence": ("cosim-formation convergence paper-table1 --steps 0.02 0.01 "
                    "--stop-time 10",
                    "cosim-formation convergence paper-table1 --steps 0.02 0.01 0.005 "
                    "--algorithm jacobi gauss-seidel --stop-time 5 "
                    "--out results/convergence-both"),
    "export-ssp": ("cosim-formation export-ssp ssp-formation --out f.ssp --check",),
    "export-fmu": ("cosim-formation export-fmu paper-table1 --out table1.fmu",
                   "cosim-formation export-fmu ssp-formation --fmi-version 3"),
}
#: the order the examples run in from an empty folder (the FMUs first, results before
#: the commands that read them)
EXAMPLE_ORDER = ("build-fmus", "scenarios", "make-formation", "fmu", "run", "report",
                 "compare-results", "analyze", "fidelity", "convergence", "sweep",
                 "export-ssp", "export-fmu")
#: the examples of ``cosim-formation --help``
MAIN_EXAMPLES = ("cosim-formation build-fmus", "cosim-formation run paper-table1",
                 "cosim-formation COMMAND --help")


def _document(parser: argparse.ArgumentParser, name: str) -> None:
    """Give a parser and its sub-commands' parsers their examples (and descriptions).

    Each also accepts ``--debug``, so that it may follow the command name as well.
    """
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    if name in EXAMPLES:
        parser.epilog = "examples:\n" + "\n".join(f"  {e}" for e in EXAMPLES[name])
    if DEBUG not in parser._option_string_actions:
        # SUPPRESS: a sub-command's parser leaves the value the main parser set
        parser.add_argument(DEBUG, action="store_true", default=argparse.SUPPRESS,
                            help=DEBUG_HELP)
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
        epilog="examples:\n" + "\n".join(f"  {e}" for e in MAIN_EXAMPLES),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument(DEBUG, action="store_true", help=DEBUG_HELP)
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
        70 an unexpected error (a bug), 128 + the signal when interrupted (see the module
        docstring). Wrong options, ``--help`` and ``--version`` raise argparse's
        SystemExit (status 2 or 0).

    """
    cwd = os.getcwd()
    try:
        return _main(argv)
    finally:
        _restore_cwd(cwd)


def _restore_cwd(cwd: str) -> None:
    """Go back to ``cwd``: fmpy leaves an FMU's binary folder as cwd when loading fails."""
    with contextlib.suppress(OSError):  # OSError: the folder it left us in is gone
        if os.getcwd() == cwd:
            return
    with contextlib.suppress(OSError):
        os.chdir(cwd)


def _main(argv: Sequence[str] | None) -> int:
    name = "cosim-formation"
    args_list = list(sys.argv[1:] if argv is None else argv)
    # known before anything is parsed: the error may come from a sub-command's import
    debug = DEBUG in args_list[:args_list.index("--") if "--" in args_list else None]
    try:  # argparse's SystemExit (--help, --version: 0; a wrong option: 2) is not caught
        parser, subparsers = _parser()
        # Parse the command name first (after the main parser's --debug), then let its
        # module add its own arguments.
        head = next((i for i, a in enumerate(args_list) if a != DEBUG), len(args_list))
        if head < len(args_list) and not args_list[head].startswith("-") and \
                args_list[head] not in COMMANDS:
            import difflib

            close = difflib.get_close_matches(args_list[head], list(COMMANDS), n=1)
            if close:  # argparse's usage error (exit 2), with the command meant
                parser.error(f"argument COMMAND: invalid choice: {args_list[head]!r} (did "
                             f"you mean {close[0]!r}? 'cosim-formation --help' lists them)")
        known, _ = parser.parse_known_args(args_list[:head + 1])
        name = f"cosim-formation {known.command}"
        module = importlib.import_module(known._module)
        module.add_arguments(subparsers[known.command])
        _document(subparsers[known.command], known.command)
        args = parser.parse_args(args_list)
        args._argv = list(args_list)  # the command line, for a run's provenance
        return int(module.run(args))
    except SimulationError as exc:  # the input was fine, the run failed part way
        return _say(f"{name}: run failed: {exc}", EXIT_FAILED)
    except CosimError as exc:
        return _say(f"{name}: error: {exc}", EXIT_INPUT)
    except (KeyboardInterrupt, Interrupted) as exc:
        return _interrupted(name, "SIGINT" if isinstance(exc, KeyboardInterrupt) else str(exc))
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
    except Exception as exc:  # a bug: one line, the traceback in a file (or --debug)
        if RECEIVED:  # what a signal left behind: the interruption is reported
            return _interrupted(name, RECEIVED[0])
        return _unexpected(name, exc, args_list, debug=debug)


def _say(message: str, code: int) -> int:
    if RECEIVED:
        # the error is what the signal left behind (an ImportError of the import it
        # interrupted, a library's wrapped exception): report the signal instead
        return _interrupted(message.partition(": ")[0], RECEIVED[0])
    with contextlib.suppress(OSError, ValueError):
        print(message, file=sys.stderr)
    return code


def _interrupted(command: str, signal_name: str) -> int:
    """Say that ``signal_name`` interrupted the command; 128 + the signal."""
    if signal_name == "SIGPIPE":
        return _quiet_pipe()
    with contextlib.suppress(OSError, ValueError):
        print(f"{command}: interrupted ({signal_name}); earlier results are left as they were",
              file=sys.stderr)
    return signal_status(signal_name)


def _quiet_pipe() -> int:
    """The reader of our output went away: stop quietly (no flush error at exit)."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    return EXIT_PIPE


def _unexpected(command: str, exc: Exception, argv: Sequence[str], *, debug: bool) -> int:
    """Report an error the package did not expect (a bug): exit 70.

    One line names the exception and the file its traceback was written to
    (:func:`write_traceback`); with ``debug``, the traceback goes to stderr instead (as it
    does when no file can be written).
    """
    import traceback

    kind = type(exc)
    kind_name = kind.__qualname__ if kind.__module__ == "builtins" \
        else f"{kind.__module__}.{kind.__qualname__}"
    message = " ".join(str(exc).splitlines())
    line = f"{command}: {UNEXPECTED} (a bug): {kind_name}" + (f": {message}" if message else "")
    path = None if debug else write_traceback(exc, argv)
    with contextlib.suppress(OSError, ValueError):
        if path is not None:
            print(f"{line}; the traceback is in {path}", file=sys.stderr)
        else:
            traceback.print_exception(exc, file=sys.stderr)
            print(line if debug else f"{line}; no file could hold the traceback (above)",
                  file=sys.stderr)
    return EXIT_BUG


def crash_folders() -> list[Path]:
    """Where the traceback of an unexpected error is written, in order of preference.

    ``crashes/`` of the cache folder (:func:`cosim_formation.cachedir.cache_dir`), unless
    the cache is off, then the system's temporary folder.
    """
    import tempfile

    from cosim_formation.cachedir import cache_dir

    cache = cache_dir()
    return [*([cache / CRASHES] if cache is not None else []), Path(tempfile.gettempdir())]


def write_traceback(exc: BaseException, argv: Sequence[str]) -> Path | None:
    """Write the traceback of ``exc`` to a new file; its path, or None when none could be.

    The file is ``crash-YYYYmmdd-HHMMSS-PID.txt`` in the first of :func:`crash_folders`
    that can hold it (``cosim-formation-crash-...`` in the temporary folder), readable by
    the user only. It starts with the version, the command line and the time.
    """
    import platform
    import shlex
    import traceback

    now = time.localtime()
    text = (f"cosim-formation {__version__}, Python {platform.python_version()}, "
            f"{platform.platform()}\n"
            f"command: cosim-formation {shlex.join(argv)}\n"
            f"time: {time.strftime('%Y-%m-%d %H:%M:%S %z', now)}, pid {os.getpid()}\n\n"
            + "".join(traceback.format_exception(exc)))
    stem = f"crash-{time.strftime('%Y%m%d-%H%M%S', now)}-{os.getpid()}"
    for folder in crash_folders():
        prefix = "" if folder.name == CRASHES else "cosim-formation-"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            for n in range(100):  # the same second in the same process: numbered
                path = folder / f"{prefix}{stem}{f'-{n}' if n else ''}.txt"
                try:
                    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
                except FileExistsError:
                    continue
                with os.fdopen(fd, "w", encoding="utf-8") as file:
                    file.write(text)
                return path
        except OSError:  # a folder that cannot be made or written: the next one
            continue
    return None


def console() -> None:
    """The console entry point: :func:`main`, then exit with its status.

    The output is flushed here, so that a closed pipe is seen while the handlers still
    run; an interrupted command (status above 128) leaves through :func:`os._exit` (no
    interpreter shut-down that a second signal could interrupt).
    """
    install_signal_handlers()
    try:
        code = main()
        sys.stdout.flush()
    except (KeyboardInterrupt, Interrupted) as exc:
        code = signal_status("SIGINT" if isinstance(exc, KeyboardInterrupt) else str(exc))
    except OSError:
        code = _quiet_pipe()
    if code > 128:
        with contextlib.suppress(OSError, ValueError):
            sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    console()
