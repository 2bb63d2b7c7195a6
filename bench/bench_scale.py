"""Performance and scale of the master, side by side, in one run.

Usage: python bench/bench_scale.py [--quick] [--repeat R] [--fmu-dir DIR]

Prints a table and writes bench/results.json. Every figure is the median of R runs:

- the Table 1 scenario (scenarios/paper-table1.toml, 100 s at 10 ms): wall time of the
  stepping and real-time factor;
- cost per FMU step of the Nonlinear plant at 10 ms with the same constant inputs: doStep
  alone (raw C call from Python), ECOS (ecospy, its C++ master: step_until over the whole
  run, and a Python loop of step()), our master (a command block and the plant);
- V formations of 3, 10, 30, 100, 300 followers (star links, relay shortest) for 100 s:
  wall time and peak memory (ru_maxrss of a fresh subprocess per run; all signals
  recorded every 10th step);
- memory of a 10-follower V over 100 s and 1,000 s with nothing recorded, and with every
  signal recorded every 100th step;
- build-fmus (all models).

--quick: 3 repetitions (1 for the largest formations and the build), formations up to 100.
Machines are noisy: compare the figures of one run with each other.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
H = 0.01
INPUTS = {"u1": 0.1, "u2": 0.0, "u3": 0.01, "u4": -0.01}


def _median(values: list[float]) -> float:
    return float(statistics.median(values))


# --- children (one measured run each, in a fresh process) --------------------------------
def child(args: argparse.Namespace) -> None:
    """Fly one generated V formation and print wall time and peak memory as JSON."""
    from cosim_formation.master import Master, Recorder
    from cosim_formation.scenario.builder import build
    from cosim_formation.scenario.formations import formation_scenario, write_scenario
    from cosim_formation.scenario.loader import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        data = formation_scenario(shape="v", followers=args.followers, topology="star",
                                  stop_time=args.stop_time, plant="LinearHover.fmu")
        path = write_scenario(data, Path(tmp) / "v.toml")
        loaded = load_scenario(path, fmu_dirs=[args.fmu_dir])
        flight = build(loaded)
        ports = flight.recorded_ports if args.every else []
        recorder = Recorder(ports, every=max(1, args.every))
        master = Master(flight.diagram, step=H, recorder=recorder, check_finite=True)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        start = time.perf_counter()
        result = master.run(args.stop_time)
        wall = time.perf_counter() - start
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"wall": wall, "maxrss_mb": peak / 1024, "before_mb": before / 1024,
                      "recorded_mb": result.values.nbytes / 2**20}))


def run_child(followers: int, stop: float, every: int, fmu_dir: Path) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", "--followers", str(followers),
                          "--stop-time", str(stop), "--every", str(every),
                          "--fmu-dir", str(fmu_dir)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# --- measurements -------------------------------------------------------------------------
def table1(repeat: int, fmu_dir: Path) -> dict:
    from cosim_formation.master import Master, Recorder
    from cosim_formation.scenario.builder import build
    from cosim_formation.scenario.loader import load_scenario

    loaded = load_scenario(REPO / "scenarios" / "paper-table1.toml", fmu_dirs=[fmu_dir])
    walls = []
    for _ in range(repeat):
        flight = build(loaded)
        master = Master(flight.diagram, step=H, recorder=Recorder(flight.recorded_ports),
                        check_finite=True)
        start = time.perf_counter()
        master.run(loaded.scenario.simulation.stop_time)
        walls.append(time.perf_counter() - start)
    wall = _median(walls)
    return {"wall_s": wall, "real_time_factor": loaded.scenario.simulation.stop_time / wall,
            "runs": walls}


def ecos_step(path: Path, steps: int) -> dict:
    sys.path.insert(0, str(REPO / "tests" / "interop"))
    from ecos_support import import_ecospy

    ecos = import_ecospy()
    out = {}
    for mode in ("step_until", "step() loop"):
        structure = ecos.EcosSimulationStructure()
        structure.add_model("plant", str(path))
        structure.add_parameter_set("start", {f"plant::{k}": v for k, v in INPUTS.items()})
        sim = ecos.EcosSimulation(structure=structure, step_size=H)
        try:
            sim.init(parameter_set="start")
            start = time.perf_counter()
            if mode == "step_until":
                sim.step_until(steps * H)
            else:
                step = sim.step
                for _ in range(steps):
                    step()
            out[mode] = (time.perf_counter() - start) / steps
            sim.terminate()
        finally:
            sim.free()
            structure.free()
    return out


def fmu_step(repeat: int, fmu_dir: Path, steps: int) -> dict:
    sys.path.insert(0, str(REPO / "bench"))
    import bench_master

    path = fmu_dir / "Nonlinear.fmu"
    runs: dict[str, list[float]] = {}
    for _ in range(repeat):
        bare = bench_master.bare_loops(path, steps)
        ours = bench_master.master_loops(path, steps)
        ecos = ecos_step(path, steps)
        for label, value in {"doStep alone (raw C call from Python)":
                             bare["doStep alone (raw C call)"],
                             "ECOS step_until (C++ loop)": ecos["step_until"],
                             "ECOS step() from Python": ecos["step() loop"],
                             "our master: command block + plant":
                             ours["master: command block + plant, no recording"],
                             "our master: plant alone":
                             ours["master: plant alone, no recording"]}.items():
            runs.setdefault(label, []).append(value * 1e6)
    return {label: _median(v) for label, v in runs.items()}


def formations(sizes: list[int], repeat: int, fmu_dir: Path, stop: float) -> dict:
    out = {}
    for n in sizes:
        reps = repeat if n <= 30 else max(1, repeat // 3)
        rows = [run_child(n, stop, 10, fmu_dir) for _ in range(reps)]
        out[str(n)] = {"wall_s": _median([r["wall"] for r in rows]),
                       "maxrss_mb": _median([r["maxrss_mb"] for r in rows]),
                       "before_run_mb": _median([r["before_mb"] for r in rows]),
                       "recorded_mb": rows[0]["recorded_mb"], "runs": len(rows)}
        print(f"  V {n:4d} followers: {out[str(n)]['wall_s']:8.2f} s, peak "
              f"{out[str(n)]['maxrss_mb']:7.1f} MB", flush=True)
    return out


def long_run(fmu_dir: Path, repeat: int) -> dict:
    out = {}
    for stop in (100.0, 1000.0):
        for every, label in ((0, "nothing recorded"), (100, "all signals every 100th step")):
            rows = [run_child(10, stop, every, fmu_dir) for _ in range(max(1, repeat // 3))]
            out[f"{stop:g} s, {label}"] = {
                "maxrss_mb": _median([r["maxrss_mb"] for r in rows]),
                "recorded_mb": rows[0]["recorded_mb"],
                "wall_s": _median([r["wall"] for r in rows])}
    return out


def build_time(repeat: int) -> dict:
    from cosim_formation.export import build_fmus

    walls = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            build_fmus(out_dir=Path(tmp), modelica_dir=REPO / "modelica")
            walls.append(time.perf_counter() - start)
    return {"wall_s": _median(walls), "runs": walls}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeat", type=int, default=None)
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--followers", type=int, default=3, help=argparse.SUPPRESS)
    parser.add_argument("--stop-time", type=float, default=100.0, help=argparse.SUPPRESS)
    parser.add_argument("--every", type=int, default=10, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args)
        return
    repeat = args.repeat or (3 if args.quick else 5)
    sizes = [3, 10, 30, 100] if args.quick else [3, 10, 30, 100, 300]
    results: dict = {"repeat": repeat}
    print(f"median of {repeat} runs (fewer for the largest formations)", flush=True)
    results["table1"] = t1 = table1(repeat, args.fmu_dir)
    print(f"Table 1 scenario, 100 s at 10 ms: {t1['wall_s']:.3f} s stepping, "
          f"{t1['real_time_factor']:.0f} x real time", flush=True)
    results["per_fmu_step_us"] = per = fmu_step(repeat, args.fmu_dir, args.steps)
    print(f"Nonlinear plant, us per FMU step ({args.steps} steps):")
    for label, value in per.items():
        print(f"  {label:44s} {value:8.3f}")
    ratio = per["our master: command block + plant"] / per["ECOS step_until (C++ loop)"]
    results["master_over_ecos"] = ratio
    print(f"  our master / ECOS step_until: {ratio:.2f}", flush=True)
    print("V formations, star links, 100 s (all signals recorded every 10th step):")
    results["formations"] = formations(sizes, repeat, args.fmu_dir, 100.0)
    results["memory_vs_time"] = mem = long_run(args.fmu_dir, repeat)
    print("V of 10 followers, peak memory against simulated time:")
    for label, row in mem.items():
        print(f"  {label:40s} peak {row['maxrss_mb']:7.1f} MB (recorded "
              f"{row['recorded_mb']:.2f} MB, {row['wall_s']:.1f} s)")
    results["build_fmus"] = b = build_time(1 if args.quick else max(1, repeat // 2))
    print(f"build-fmus (all models): {b['wall_s']:.1f} s", flush=True)
    (REPO / "bench" / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    print("written: bench/results.json")


if __name__ == "__main__":
    main()
