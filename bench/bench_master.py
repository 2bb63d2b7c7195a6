"""Cost of the master per FMU step, beside bare fmpy loops, for the Nonlinear plant at 10 ms.

Usage: python bench/bench_master.py [--fmu PATH] [--steps N] [--repeat R]

Without --fmu the plant FMUs are built into a temporary folder first. Prints the median over
R repetitions of the wall time per step (us) of

- doStep alone (the raw C function, no argument conversion),
- doStep alone through fmpy's FMU2Slave.doStep,
- a bare fmpy loop: setReal + doStep + getReal through FMU2Slave,
- the master stepping the plant alone (inputs at their start values), recording nothing,
- the master with a Python block feeding U (4,) to the plant, recording nothing,
- the same recording the 12 outputs every step,

and the master's overhead over doStep alone. Machines are noisy: compare the figures of one
run with each other.
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

from cosim_formation.fmu import FMUBlock, PlantBlock
from cosim_formation.master import Block, Diagram, Master, Port, Recorder

H = 0.01
INPUTS = ["u1", "u2", "u3", "u4"]
OUTPUTS = ["x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta", "phi", "dphi"]


class Hold(Block):
    """Constant command U (4,), written once per output call."""

    def __init__(self) -> None:
        super().__init__("cmd", outputs=[Port("U", (4,), ("N", "rad/s2", "rad/s2", "rad/s2"))])
        self.value = np.array([0.1, 0.0, 0.01, -0.01])

    def on_bind(self) -> None:
        self._U = self.y["U"]

    def output(self, t: float) -> None:
        self._U[...] = self.value


def _slave(path: Path) -> tuple[FMU2Slave, object, list[int], list[int]]:
    md = fmpy.read_model_description(str(path))
    unzip = fmpy.extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, unzip, [vrs[n] for n in INPUTS], [vrs[n] for n in OUTPUTS]


def bare_loops(path: Path, steps: int) -> dict[str, float]:
    """Per-step time (s) of doStep alone (raw and fmpy) and of fmpy's set+step+get."""
    fmu, _, vin, vout = _slave(path)
    out = {}
    raw = fmu.dll["fmi2DoStep"]
    raw.restype = ctypes.c_int
    comp, tc, hc, true = ctypes.c_void_p(fmu.component), ctypes.c_double(), \
        ctypes.c_double(H), ctypes.c_int(1)
    start = time.perf_counter()
    for k in range(steps):
        tc.value = k * H
        if raw(comp, tc, hc, true) > 1:
            raise RuntimeError("doStep failed")
    out["doStep alone (raw C call)"] = (time.perf_counter() - start) / steps
    start = time.perf_counter()
    for k in range(steps, 2 * steps):
        fmu.doStep(k * H, H)
    out["doStep alone (FMU2Slave.doStep)"] = (time.perf_counter() - start) / steps
    u = [0.1, 0.0, 0.01, -0.01]
    start = time.perf_counter()
    for k in range(2 * steps, 3 * steps):
        fmu.setReal(vin, u)
        fmu.doStep(k * H, H)
        fmu.getReal(vout)
    out["fmpy setReal + doStep + getReal"] = (time.perf_counter() - start) / steps
    fmu.terminate()
    fmu.freeInstance()
    return out


def master_loops(path: Path, steps: int) -> dict[str, float]:
    """Per-step time (s) of the master in three set-ups."""
    out = {}
    alone = FMUBlock("plant", path, inputs=[], outputs=OUTPUTS)
    cases = {
        "master: plant alone, no recording": (Diagram().add(alone), Recorder([])),
    }
    for label, record in (("master: command block + plant, no recording", Recorder([])),
                          ("master: command block + plant, 12 outputs recorded",
                           Recorder(["plant.X"]))):
        d = Diagram().add(Hold(), PlantBlock("plant", path, vector=True))
        d.connect("cmd.U", "plant.U")
        cases[label] = (d, record)
    for label, (diagram, recorder) in cases.items():
        master = Master(diagram, step=H, recorder=recorder)
        start = time.perf_counter()
        master.run(steps * H)
        out[label] = (time.perf_counter() - start) / steps
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, help="Nonlinear.fmu (built when omitted)")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = args.fmu
        if path is None:
            from cosim_formation.export import build_fmus

            path = build_fmus(out_dir=Path(tmp), models=["Nonlinear"])["Nonlinear"]
        runs: dict[str, list[float]] = {}
        for _ in range(args.repeat):
            for label, value in (bare_loops(path, args.steps)
                                 | master_loops(path, args.steps)).items():
                runs.setdefault(label, []).append(value)
    med = {label: statistics.median(v) * 1e6 for label, v in runs.items()}
    print(f"Nonlinear plant, h = {H * 1e3:g} ms, {args.steps} steps, "
          f"median of {args.repeat} repetitions (us per FMU step)")
    for label, value in med.items():
        print(f"  {label:52s} {value:8.3f}")
    base = med["doStep alone (raw C call)"]
    print("master overhead over doStep alone (raw C call):")
    for label, value in med.items():
        if label.startswith("master"):
            print(f"  {label:52s} {value - base:+8.3f}")


if __name__ == "__main__":
    main()
