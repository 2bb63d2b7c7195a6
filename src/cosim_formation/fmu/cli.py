"""``cosim-formation fmu info|validate|simulate PATH``: any FMI 2.0 / 3.0 CS FMU.

- ``info`` lists the variables (name, causality, variability, type, unit, start,
  description).
- ``validate`` runs fmpy's validation of the model description, then a short simulation
  in the master (the FMU's default experiment, at most 1000 steps).
- ``simulate`` runs the FMU alone in the master and writes a CSV with a ``time`` column and
  one column per real output, named as in the FMU. ``--input CSV`` gives a ``time`` column
  and columns named after FMU inputs; the value at a communication point t_k is the row
  with the largest time <= t_k (sample and hold; the first row before it starts).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np
from fmpy.validation import validate_fmu

from cosim_formation.errors import CosimError, FMUError
from cosim_formation.fmu.block import FMUBlock
from cosim_formation.fmu.description import load_description, variable_unit
from cosim_formation.limits import MAX_STEPS, MAX_TIME, MIN_STEP
from cosim_formation.master import Block, Diagram, Master, Port, Recorder, Result
from cosim_formation.options import number

VALIDATE_MAX_STEPS = 1000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``info``, ``validate`` and ``simulate`` sub-commands."""
    sub = parser.add_subparsers(dest="fmu_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="list the FMU's variables")
    info.add_argument("path", type=Path, metavar="PATH")
    val = sub.add_parser("validate", help="fmpy validation and a short simulation")
    val.add_argument("path", type=Path, metavar="PATH")
    sim = sub.add_parser("simulate", help="simulate the FMU alone and write a CSV")
    sim.add_argument("path", type=Path, metavar="PATH")
    sim.add_argument("--stop-time", type=number(0.0, MAX_TIME, low_open=True), required=True,
                     help="stop time, s")
    sim.add_argument("--step", type=number(MIN_STEP, MAX_TIME), default=0.01,
                     help="communication step, s")
    sim.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                     help="a start value (repeat for more)")
    sim.add_argument("--input", type=Path, metavar="CSV", help="input signals")
    sim.add_argument("--out", type=Path, metavar="FILE", help="CSV to write (default stdout)")


def run(args: argparse.Namespace) -> int:
    """Run the chosen action; FMUError on a user error."""
    if args.fmu_command == "info":
        return _info(args.path)
    if args.fmu_command == "validate":
        return _validate(args.path)
    start = _parse_starts(args.start)
    if args.stop_time / args.step > MAX_STEPS:
        raise CosimError(f"--stop-time {args.stop_time:g} s is {args.stop_time / args.step:.3g} "
                         f"steps of {args.step:g} s (allowed: at most {MAX_STEPS} steps)")
    result = simulate_alone(args.path, stop_time=args.stop_time, step=args.step, start=start,
                            input_csv=args.input)
    if args.out is None:
        print(",".join(("time", *result.columns)))
        np.savetxt(sys.stdout, np.column_stack([result.time, result.values]),
                   delimiter=",", fmt="%.17g")
    else:
        result.write_csv(args.out)
    return 0


def _info(path: Path) -> int:
    md = load_description(path)
    kinds = [k for k, v in (("CS", md.coSimulation), ("ME", md.modelExchange)) if v]
    print(f"{md.modelName}: FMI {md.fmiVersion} ({', '.join(kinds)}), "
          f"{len(md.modelVariables)} variables")
    rows = [("name", "causality", "variability", "type", "unit", "start", "description")]
    for v in md.modelVariables:
        rows.append((v.name, v.causality or "", v.variability or "", v.type,
                     variable_unit(v) or "", "" if v.start is None else str(v.start),
                     v.description or ""))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    for row in rows:
        print("  ".join(c.ljust(w) for c, w in zip(row[:-1], widths, strict=True)) + "  " +
              row[-1])
    return 0


def _validate(path: Path) -> int:
    md = load_description(path)
    problems = validate_fmu(str(path))
    if problems:
        raise FMUError(f"{path.name}: fmpy's validation found {len(problems)} problem(s): "
                       + "; ".join(str(p) for p in problems))
    experiment = md.defaultExperiment
    stop = float(getattr(experiment, "stopTime", None) or 1.0)
    step = float(getattr(experiment, "stepSize", None) or stop / 100)
    steps = min(VALIDATE_MAX_STEPS, max(1, round(stop / step)))
    result = simulate_alone(path, stop_time=steps * step, step=step, start={}, input_csv=None)
    finite = bool(np.isfinite(result.values).all())
    if not finite:
        raise FMUError(f"{path.name}: the short simulation gave non-finite outputs")
    print(f"{path.name}: valid (fmpy validation passed; {steps} steps of {step:g} s "
          f"simulated, {len(result.columns)} outputs finite)")
    return 0


def _parse_starts(items: list[str]) -> dict[str, str]:
    start = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise FMUError(f"--start {item!r}: expected NAME=VALUE")
        start[name.strip()] = value.strip()
    return start


class _HeldInputs(Block):
    """Sample-and-hold of a table of input rows, one vector output."""

    def __init__(self, times: np.ndarray, values: np.ndarray) -> None:
        super().__init__("inputs", outputs=[Port("u", (values.shape[1],), None)])
        self.times, self.values = times, values

    def output(self, t: float) -> None:
        i = max(0, int(np.searchsorted(self.times, t + 1e-12 * max(1.0, abs(t)),
                                       side="right")) - 1)
        self.y["u"][...] = self.values[i]


def _read_inputs(path: Path, fmu: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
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


def simulate_alone(path: Path, *, stop_time: float, step: float, start: dict[str, object],
                   input_csv: Path | None) -> Result:
    """Run one FMU in the master; columns are named after the FMU's outputs.

    Returns
    -------
    Result
        ``time`` (s) and one column per real output variable of the FMU.

    """
    inputs: dict[str, list[str]] | list[str] = []
    diagram = Diagram()
    if input_csv is not None:
        names, times, values = _read_inputs(input_csv, path)
        inputs = {"u": names}
        diagram.add(_HeldInputs(times, values))
    block = FMUBlock("fmu", path, inputs=inputs, start=start)
    try:
        diagram.add(block)
        if input_csv is not None:
            diagram.connect("inputs.u", "fmu.u")
        names = [f"fmu.{p}" for p in block.outputs]
        result = Master(diagram, step=step, recorder=Recorder(names)).run(stop_time)
    finally:
        block.close()
    columns = tuple(v.name for v in block._out_vars)
    return Result(time=result.time, columns=columns, values=result.values, ports={})
