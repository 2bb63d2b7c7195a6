"""``cosim-formation fmu info|validate|simulate|plant-map PATH``: any FMI 2.0 / 3.0 FMU.

Co-Simulation FMUs are stepped by the FMU; a Model Exchange FMU (FMI 2.0 or 3.0) is integrated
inside its block (``--interface me``, chosen by itself when the FMU has only that one).

- ``info`` lists the variables (name, causality, variability, type, dimensions, unit,
  start, description) and the FMU's interfaces and binaries.
- ``validate`` runs fmpy's validation of the model description, then a bounded simulation
  in the master: from the default experiment's start, at most ``--max-steps`` steps
  (default 1000) of the default experiment's step size (else 0.01 s, or less when the
  experiment is shorter), and at most ``--wall-time`` seconds (default 10) of computing,
  checked after each step; it says what it checked.
- ``simulate`` runs the FMU alone in the master and writes a CSV with a ``time`` column and
  one column per output, of every type, named as in the FMU (stdout by default). Start and
  stop times and the step default to the FMU's default experiment. ``--input CSV`` gives a
  ``time`` column and columns named after FMU inputs (numbers; 0/1 for booleans); at a
  communication point t_k an input is the row with the largest time <= t_k
  (``--input-mode hold``, the default: sample and hold, the first row before it starts) or
  linearly interpolated between the rows around t_k (``--input-mode linear``; held
  beyond the ends; integer and boolean inputs are always held).
- ``plant-map`` writes a ready plant map for the FMU (TOML,
  :mod:`cosim_formation.fmu.map_skeleton`): its own names and the units it leaves out,
  for ``run --plant-map``.

PATH is looked for as a scenario's plant is (:func:`cosim_formation.resources.find_fmu`):
relative to the working folder, a bare file name also in ``./fmus``.

Errors: an FMU that cannot be read, loaded, instantiated or initialised, or is of no
supported kind, exits 2 with one line; a run that fails part way exits 1 after writing
the rows computed up to the failure. Messages name the FMU file, the FMI function and the
time and quote the FMU's last log messages. ``--isolation process`` runs the FMU in a host
process of its own (the default for an FMU this package did not build): a crash, an exit
or a call longer than ``--call-timeout`` fails the run that way instead of ending this
process (see :mod:`cosim_formation.fmu.isolation`). The FMU's
log goes to stderr (``--log-file`` for a file), never to stdout; ``--log-level`` chooses
what is written (``off``, ``error``, ``warning`` by default, ``info`` with the FMU's debug
logging on).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
import time
from collections.abc import Mapping
from contextlib import ExitStack
from pathlib import Path

import numpy as np
from fmpy.model_description import ModelDescription, ModelVariable

from cosim_formation.errors import FMUError, SimulationError
from cosim_formation.fmu.block import FMUBlock
from cosim_formation.fmu.description import (
    load_description,
    port_name,
    variable_shape,
    variable_unit,
    variables_by_name,
)
from cosim_formation.fmu.isolation import MODES
from cosim_formation.fmu.log import LEVELS, configure
from cosim_formation.fmu.model_exchange import SOLVERS
from cosim_formation.limits import MAX_STEPS, MAX_TIME, MIN_STEP
from cosim_formation.master import Block, Diagram, Master, Port, Recorder, Result
from cosim_formation.master.block import EndRun
from cosim_formation.master.simulation import BlockFailedError
from cosim_formation.options import number
from cosim_formation.policy import MAX_CALL_TIMEOUT

#: ``validate``: default largest number of steps
VALIDATE_MAX_STEPS = 1000
#: ``validate``: default wall-time budget, s
VALIDATE_WALL_TIME = 10.0
#: ``validate``: step when the FMU's default experiment gives none, s
VALIDATE_STEP = 0.01


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``info``, ``validate`` and ``simulate`` sub-commands."""
    sub = parser.add_subparsers(dest="fmu_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="list the FMU's variables, types and dimensions",
                          description="List the FMU's variables: name, causality, "
                          "variability, type, dimensions, unit, start value, description.")
    val = sub.add_parser("validate", help="fmpy validation and a short, bounded simulation",
                         description="Check the model description with fmpy's validation, "
                         "then simulate the FMU alone in our master for a short, bounded "
                         "time (--max-steps, --wall-time).")
    val.add_argument("--max-steps", type=int, default=VALIDATE_MAX_STEPS,
                     help=f"most steps simulated (default {VALIDATE_MAX_STEPS})")
    val.add_argument("--wall-time", type=float, default=VALIDATE_WALL_TIME,
                     help=f"most seconds of computing (default {VALIDATE_WALL_TIME:g})")
    sim = sub.add_parser("simulate", help="simulate the FMU alone and write a CSV",
                         description="Simulate the FMU alone in our master and write a CSV: "
                         "time, then one column per output, named as in the FMU.")
    sim.add_argument("--start-time", type=number(-MAX_TIME, MAX_TIME),
                     help="start time, s (default: the FMU's)")
    sim.add_argument("--stop-time", type=number(-MAX_TIME, MAX_TIME),
                     help="stop time, s (default: the FMU's)")
    sim.add_argument("--step", type=number(MIN_STEP, MAX_TIME),
                     help="communication step, s (default: the FMU's, else span/500)")
    sim.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                     help="a start value (repeat for more; default: the FMU's own)")
    sim.add_argument("--input", type=Path, metavar="CSV",
                     help="input signals: a time column and columns named after FMU "
                     "inputs (default: no input, the start values)")
    sim.add_argument("--input-mode", choices=("hold", "linear"), default="hold",
                     help="between input rows: hold the last (default) or interpolate")
    sim.add_argument("--out", type=Path, metavar="FILE", help="CSV to write (default stdout)")
    sim.add_argument("--interface", choices=("cs", "me"),
                     help="Co-Simulation or Model Exchange (default: the FMU's only one, "
                          "else cs)")
    sim.add_argument("--solver", choices=SOLVERS, default="LSODA",
                     help="integrator of a Model Exchange FMU (default LSODA)")
    sim.add_argument("--isolation", choices=MODES, default=None,
                     help="'process': the FMU in a host process of its own (a crash or "
                          "a hang fails the run, the rows up to it are written), 'none': in "
                          "this process; default: $COSIM_FORMATION_ISOLATION, else a host "
                          "process for FMUs cosim-formation did not build")
    sim.add_argument("--call-timeout", type=number(0.0, MAX_CALL_TIMEOUT, low_open=True),
                     default=None, metavar="S",
                     help="time limit of one FMI call of an isolated FMU, s (default 60); "
                          "refused for an FMU in this process")
    pmap = sub.add_parser("plant-map", help="write a ready plant map for the FMU (TOML)",
                          description="Write a plant map (docs/fmus.md) for an FMU with its "
                          "own names or no units: each plant-interface variable on the FMU's "
                          "variable of that name, else the closest one; the units it leaves "
                          "out declared. Check the entries marked '#', then give it to "
                          "run --plant-map.")
    pmap.add_argument("--out", type=Path, metavar="FILE",
                      help="TOML file to write (default stdout)")
    pmap.add_argument("--force", action="store_true",
                      help="replace --out even when it holds something else")
    sim.add_argument("--force", action="store_true",
                     help="replace --out even when it holds something else (the same "
                          "simulation replaces its own CSV without it)")
    for p in (info, val, sim, pmap):
        p.add_argument("path", type=Path, metavar="PATH",
                       help="the FMU file (.fmu), FMI 2.0 or 3.0")
        p.add_argument("--log-level", choices=list(LEVELS), default="warning",
                       help="FMU log messages written (default warning)")
        p.add_argument("--log-file", type=Path, metavar="FILE",
                       help="write the FMU's log here (default: stderr)")


def run(args: argparse.Namespace) -> int:
    """Run the chosen action; FMUError on a user error, SimulationError on a failed run."""
    with ExitStack() as stack:
        stream = None
        if args.log_file is not None:
            stream = stack.enter_context(args.log_file.open("w"))
        configure(level=args.log_level, stream=stream)
        try:
            return _dispatch(args)
        finally:
            configure()


def _dispatch(args: argparse.Namespace) -> int:
    from cosim_formation.resources import find_fmu, missing_fmu

    found = find_fmu(args.path)  # as --plant and a scenario's plant are looked for
    if found is None:
        raise FMUError(missing_fmu(args.path))
    args.path = found
    if args.fmu_command == "info":
        return _info(args.path)
    if args.fmu_command == "validate":
        return _validate(args.path, max_steps=args.max_steps, wall_time=args.wall_time)
    if args.fmu_command == "plant-map":
        return _plant_map(args.path, out=args.out, force=args.force)
    start_time, stop_time, step = _experiment(args.path, args.start_time, args.stop_time,
                                              args.step)
    if args.out is not None:
        from cosim_formation.atomic import check_output

        check_output(args.out, folder=False)  # before the simulation: "cannot write ..."
    if (stop_time - start_time) / step > MAX_STEPS:
        raise FMUError(f"{args.path.name}: {stop_time - start_time:g} s in steps of {step:g} s "
                       f"is more than {MAX_STEPS} steps (allowed: at most {MAX_STEPS})")
    try:
        result = simulate_alone(args.path, start_time=start_time, stop_time=stop_time,
                                step=step, start=_parse_starts(args.start),
                                input_csv=args.input, input_mode=args.input_mode,
                                interface=args.interface, solver=args.solver,
                                isolation=args.isolation, call_timeout=args.call_timeout)
    except BlockFailedError as exc:  # the rows up to the failure are written all the same
        partial = exc.result
        where = "stdout" if args.out is None else str(args.out)
        _write(partial, args.out, force=args.force)
        last = f"up to t = {partial.time[-1]:.10g} s" if len(partial) else "none"
        raise SimulationError(f"{exc}; the rows computed ({len(partial)}, {last}) are in "
                              f"{where}") from exc
    _write(result, args.out, force=args.force)
    if result.ended:
        print(f"{args.path.name}: {result.ended}", file=sys.stderr)
    return 0


def _write(result: Result, out: Path | None, *, force: bool) -> None:
    """Write the rows to stdout or, whole, to ``out`` (refusing a file another wrote)."""
    if out is None:
        result.write_csv_to(sys.stdout)
        return
    from cosim_formation.atomic import replacing_file

    with replacing_file(out, force=force) as staging:
        result.write_csv(staging)


def _plant_map(path: Path, *, out: Path | None, force: bool) -> int:
    """Print or write the ready plant map of an FMU."""
    from cosim_formation.fmu.map_skeleton import skeleton

    text = skeleton(load_description(path), source=str(path))
    if out is None:
        sys.stdout.write(text)
        return 0
    from cosim_formation.atomic import check_output, replacing_file

    check_output(out, folder=False)
    with replacing_file(out, force=force) as staging:
        staging.write_text(text, encoding="utf-8")
    print(f"{out}: plant map for {path.name}; check the entries marked '#', then: "
          f"cosim-formation run SCENARIO --plant VEHICLE={path} --plant-map VEHICLE={out}",
          file=sys.stderr)
    return 0


def _experiment(path: Path, start: float | None, stop: float | None,
                step: float | None) -> tuple[float, float, float]:
    """Start, stop and step from the options, else the FMU's default experiment."""
    md = load_description(path)
    start = _default(md, "startTime") if start is None else start
    start = 0.0 if start is None else start
    stop = _default(md, "stopTime") if stop is None else stop
    if stop is None:
        raise FMUError(f"{path.name}: no default experiment stop time; give --stop-time")
    if stop <= start:
        raise FMUError(f"{path.name}: stop time {stop:g} s is not after start time {start:g} s")
    step = _default(md, "stepSize") if step is None else step
    step = (stop - start) / 500 if step is None else step
    if not step > 0:
        raise FMUError(f"--step {step!r}: must be positive")
    n = max(1, round((stop - start) / step))
    return start, start + n * step, step


def _default(md: ModelDescription, name: str) -> float | None:
    """The default experiment's ``name`` (startTime, stopTime, stepSize), s; None: not given."""
    value = getattr(md.defaultExperiment, name, None)
    return None if value in (None, "") else float(value)


def _info(path: Path) -> int:
    md = load_description(path)
    kinds = [name for name, attr in (("CS", "coSimulation"), ("ME", "modelExchange"),
                                     ("SE", "scheduledExecution"))
             if getattr(md, attr, None) is not None]
    print(f"{md.modelName}: FMI {md.fmiVersion} ({', '.join(kinds)}), "
          f"{len(md.modelVariables)} variables")
    variables = variables_by_name(md)
    rows = [("name", "causality", "variability", "type", "dims", "unit", "start",
             "description")]
    for v in md.modelVariables:
        dims = _dims(v, variables)
        rows.append((v.name, v.causality or "", v.variability or "", v.type, dims,
                     variable_unit(v) or "", "" if v.start is None else str(v.start),
                     v.description or ""))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    for row in rows:
        print("  ".join(c.ljust(w) for c, w in zip(row[:-1], widths, strict=True)) + "  " +
              row[-1])
    return 0


def _dims(var: ModelVariable, variables: dict[str, ModelVariable]) -> str:
    """``""`` for a scalar, ``[2,3]`` for an array, ``[n=3]`` for a structural one."""
    if not var.dimensions:
        return ""
    shape = variable_shape(var, variables)
    by_vr = {v.valueReference: v.name for v in variables.values()}
    parts = [str(n) if d.start is not None else f"{by_vr.get(d.valueReference, '?')}={n}"
             for d, n in zip(var.dimensions, shape, strict=True)]
    return f"[{','.join(parts)}]"


def _validate(path: Path, *, max_steps: int, wall_time: float) -> int:
    from cosim_formation.fmu.validation import validation_problems

    if max_steps < 1 or not wall_time > 0:
        raise FMUError("--max-steps must be >= 1 and --wall-time > 0")
    md = load_description(path)
    problems = validation_problems(path)
    if problems:
        raise FMUError(f"{path.name}: fmpy's validation found {len(problems)} problem(s): "
                       + "; ".join(str(p) for p in problems))
    start = _default(md, "startTime")
    start = 0.0 if start is None else start
    stop = _default(md, "stopTime")
    span = None if stop is None else stop - start
    step = _default(md, "stepSize")
    if step is None:
        step = VALIDATE_STEP if span is None else min(VALIDATE_STEP, span / 100)
    steps = max_steps if span is None else min(max_steps, max(1, round(span / step)))
    result = simulate_alone(path, start_time=start, stop_time=start + steps * step, step=step,
                            start={}, input_csv=None, wall_time=wall_time)
    finite = bool(np.isfinite(result.values).all())
    if not finite:
        raise FMUError(f"{path.name}: the short simulation gave non-finite outputs")
    done = len(result) - 1
    ended = f"; {result.ended}" if result.ended else ""
    print(f"{path.name}: valid: fmpy's validation of the model description passed; "
          f"{done} of {steps} steps of {step:g} s simulated from t = {start:g} s (budget "
          f"{max_steps} steps, {wall_time:g} s of computing){ended}; "
          f"{len(result.order)} outputs recorded, the real ones finite")
    return 0


def _parse_starts(items: list[str]) -> dict[str, str]:
    start = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise FMUError(f"--start {item!r}: expected NAME=VALUE")
        start[name.strip()] = value.strip()
    return start


class _TableInputs(Block):
    """Input rows as one output per column, held or linearly interpolated."""

    def __init__(self, times: np.ndarray, values: np.ndarray, ports: list[Port], *,
                 mode: str) -> None:
        super().__init__("inputs", outputs=ports)
        self.times, self.values = times, values
        self.linear = [mode == "linear" and p.dtype in ("float64", "float32") for p in ports]

    def output(self, t: float) -> None:
        i = max(0, int(np.searchsorted(self.times, t + 1e-12 * max(1.0, abs(t)),
                                       side="right")) - 1)
        for j, (name, linear) in enumerate(zip(self.outputs, self.linear, strict=True)):
            value = np.interp(t, self.times, self.values[:, j]) if linear else self.values[i, j]
            self.y[name][...] = value


def _read_inputs(path: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    if not path.is_file():
        raise FMUError(f"--input: no file {str(path)!r}")
    with path.open(newline="") as handle:
        header = next(csv.reader(handle), None)
    if not header or header[0].strip() != "time" or len(header) < 2:
        raise FMUError(f"--input {path.name}: the first column must be 'time', then inputs "
                       f"(found {header})")
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise FMUError(f"--input {path.name}: {exc}") from exc
    if table.shape[0] == 0 or np.any(np.diff(table[:, 0]) < 0):
        raise FMUError(f"--input {path.name}: needs rows with non-decreasing time")
    return [h.strip() for h in header[1:]], table[:, 0], table[:, 1:]


class _WallClock(Block):
    """Ends the run (as complete) once ``budget`` seconds of computing have passed."""

    def __init__(self, budget: float) -> None:
        super().__init__("wall_clock")
        self.budget = budget
        self.began = 0.0

    def initialize(self, t0: float) -> None:
        self.began = time.perf_counter()

    def update(self, t: float, h: float) -> None:
        if time.perf_counter() - self.began > self.budget:
            raise EndRun(f"the wall-time budget of {self.budget:g} s ran out at t = {t:g} s",
                         time=t)


def simulate_alone(path: Path, *, stop_time: float, step: float, start: Mapping[str, object],
                   input_csv: Path | None, start_time: float = 0.0, input_mode: str = "hold",
                   wall_time: float | None = None, interface: str | None = None,
                   solver: str = "LSODA", isolation: str | None = None,
                   call_timeout: float | None = None) -> Result:
    """Run one FMU in the master; columns are named after the FMU's outputs.

    Parameters
    ----------
    path : Path
        The FMU.
    stop_time, step, start_time : float
        Stop time, communication step and start time, s.
    start : Mapping
        Start values by variable name.
    input_csv : Path or None
        Input table (see the module docstring).
    input_mode : {"hold", "linear"}
        How inputs are applied between rows.
    wall_time : float, optional
        End the run early, as complete, after this many seconds of computing.
    interface : {"cs", "me"}, optional
        The FMU's interface (default: its only one, else Co-Simulation).
    solver : str
        The integrator of a Model Exchange FMU.
    isolation : {"process", "none"}, optional
        The FMU in a host process of its own, or in this one (default: the environment's
        policy: isolated unless this package built it).
    call_timeout : float, optional
        The time limit of one FMI call of the isolated FMU, s.

    Returns
    -------
    Result
        ``time`` (s) and one column per output variable of the FMU (every type).

    Raises
    ------
    FMUError
        The FMU cannot be read, loaded, instantiated or initialised (exit 2).
    BlockFailedError
        The run failed part way (exit 1); its ``result`` holds the rows up to the failure,
        named as the returned result's.

    """
    diagram = Diagram()
    names: list[str] = []
    if input_csv is not None:
        names, times, values = _read_inputs(input_csv)
    block = FMUBlock(port_name(path.stem), path, inputs=names if input_csv else [],
                     start=start, interface=interface, solver=solver, isolation=isolation,
                     call_timeout=call_timeout)
    try:
        diagram.add(block)
        if input_csv is not None:
            ports = [Port(f"c{j}", (), None, block.inputs[port_name(n)].dtype)
                     for j, n in enumerate(names)]
            diagram.add(_TableInputs(times, values, ports, mode=input_mode))
            for j, n in enumerate(names):
                diagram.connect(f"inputs.c{j}", f"{block.name}.{port_name(n)}")
        if wall_time is not None:
            diagram.add(_WallClock(wall_time))
        recorded = [f"{block.name}.{p}" for p in block.outputs]
        master = Master(diagram, step=step, recorder=Recorder(recorded))
        rename = {f"{block.name}.{port_name(v.name)}": v.name
                  for _, vs, _, _ in block._out_groups for v in vs}
        return _renamed(_run(master, path, start_time, stop_time, rename), rename)
    finally:
        block.close()


def _run(master: Master, path: Path, start_time: float, stop_time: float,
         rename: dict[str, str]) -> Result:
    try:
        return master.run(stop_time, start_time=start_time)
    except BlockFailedError as exc:
        cause = exc.__cause__
        if exc.phase == "initialize" and isinstance(cause, FMUError):
            raise FMUError(f"{path.name}: {cause}") from exc
        message = str(cause) if cause is not None else str(exc)
        raise BlockFailedError(f"{path.name}: the run failed at t = {exc.time:.10g} s: "
                               f"{message}", result=_renamed(exc.result, rename),
                               block=exc.block, phase=exc.phase, time=exc.time,
                               step=exc.step) from exc


def _renamed(result: Result, rename: dict[str, str]) -> Result:
    """The result with each port named after its FMU variable (``time`` first)."""
    def name(column: str) -> str:
        port, bracket, rest = column.partition("[")
        return rename.get(port, port) + bracket + rest

    return dataclasses.replace(
        result, columns=tuple(name(c) for c in result.columns),
        ports={rename.get(k, k): v for k, v in result.ports.items()},
        typed={rename.get(k, k): v for k, v in result.typed.items()},
        order=tuple(rename.get(k, k) for k in result.order))

