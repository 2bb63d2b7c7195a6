"""Benchmark of the plant FMUs: time per doStep (10 ms step) and time to build all FMUs.

Prints, for each FMU, the median time of one fmi2DoStep called from C (no Python in the
loop) and through fmpy's FMU2Slave, and the median wall time of ``build_fmus``.

usage: python bench/bench_fmus.py [--repeat N] [--steps N]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave

from cosim_formation.export import build_fmus
from cosim_formation.fmu.platform import fmi2_platform, fmi_header_dir

REPO = Path(__file__).resolve().parents[1]
STEP = 0.01
#: a hover-like flight with small inputs, so the integrator does typical work
INPUTS = {"u1": 0.2, "u2": 0.01, "u3": 0.002, "u4": -0.001}


def build_times(repeat: int, out: Path) -> list[float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        build_fmus(out_dir=out, modelica_dir=REPO / "modelica")
        times.append(time.perf_counter() - start)
    return times


def c_timer(tmp: Path) -> Path:
    exe = tmp / "dostep_timer"
    subprocess.run(["gcc", "-O2", "-I", str(fmi_header_dir()), "-o", str(exe),
                    str(REPO / "bench" / "dostep_timer.c"), "-ldl"], check=True)
    return exe


def dostep_c(exe: Path, fmu: Path, tmp: Path, steps: int) -> float:
    md = fmpy.read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = tmp / fmu.stem
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(unzipped)
    library = unzipped / "binaries" / fmi2_platform() / f"{fmu.stem}.so"
    args = [f"{refs[k]}={v}" for k, v in INPUTS.items()]
    out = subprocess.run([str(exe), str(library), md.guid, str(STEP), str(steps), *args],
                         capture_output=True, text=True, check=True)
    return float(out.stdout) * 1e-9


def dostep_fmpy(fmu: Path, tmp: Path, steps: int) -> float:
    md = fmpy.read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = tmp / f"{fmu.stem}-fmpy"
    fmpy.extract(str(fmu), str(unzipped))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.setReal([refs[k] for k in INPUTS], list(INPUTS.values()))
    start = time.perf_counter()
    for k in range(steps):
        slave.doStep(k * STEP, STEP)
    elapsed = time.perf_counter() - start
    slave.terminate()
    slave.freeInstance()
    return elapsed / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-fmus-"))
    try:
        builds = build_times(args.repeat, tmp / "fmus")
        exe = c_timer(tmp)
        print(f"build-fmus (all models): median {statistics.median(builds):.2f} s "
              f"over {args.repeat} runs (min {min(builds):.2f} s)")
        print(f"{'FMU':<14}{'doStep from C':>16}{'doStep via fmpy':>18}")
        for fmu in sorted((tmp / "fmus").glob("*.fmu")):
            c_times = [dostep_c(exe, fmu, tmp, args.steps) for _ in range(args.repeat)]
            py_times = [dostep_fmpy(fmu, tmp, args.steps) for _ in range(args.repeat)]
            print(f"{fmu.stem:<14}{statistics.median(c_times) * 1e6:>13.2f} us"
                  f"{statistics.median(py_times) * 1e6:>15.2f} us")
        print(f"(median of {args.repeat} runs of {args.steps} steps of {STEP * 1000:.0f} ms)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
