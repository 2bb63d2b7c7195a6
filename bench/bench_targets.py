"""The performance targets, measured in one run, against a reference commit run by this run.

Usage: .venv/bin/python bench/bench_targets.py [--repeat 5] [--reference abb3e49]
       [--followers 1000] [--runs 2] [--only table1,e2e,...] [--json bench/targets.json]
       [--markdown docs/performance.md] [--readme README.md] [--from-json FILE]
       [--only-stepping]

--markdown docs/performance.md rewrites the part of that file between the lines
``<!-- bench:start -->`` and ``<!-- bench:end -->`` with this run's table; --readme
README.md rewrites README's short table between ``<!-- bench:readme:start -->`` and
``<!-- bench:readme:end -->``. Both can be run again at any time (the sections are
replaced whole); --only measures some targets (the others are said to be not measured);
--from-json bench/targets.json writes the sections again from a saved run, measuring
nothing.

Prints (medians over --repeat, with min-max as the noise, and absolute times):

1. Table 1 stepping (the steps of master.run of scenarios/paper-table1.toml,
   ``Master.timings["steps"]``, in process, with the compiled step loop, and with the plain
   loop, the reference: the engine ``plain``, as ``run --engine plain`` flies) / the raw
   fmi2DoStep time of its three FMUs for the same 10,000 steps (C loop, no Python), the
   three taken in turn in each repeat; the whole master.run (instantiating the FMUs,
   preparing the loop, terminating) is printed beside it; ``--only-stepping`` stops after
   this one;
2. ``cosim-formation run scenarios/paper-table1.toml --no-figures`` end to end (a fresh
   process, warm caches, and once cold) / ``python -c "import numpy, fmpy"``;
3. campaign throughput in process (runs/min) on the delay-loss campaign's base, this tree
   / the reference commit (``git archive`` into a temporary folder, run with the same
   interpreter on ``PYTHONPATH``): the target is the throughput after the first run (the
   rate of a long campaign; the first run's one-time costs, imports and the first design,
   are printed apart), the rate over all runs is printed beside it;
4. a V of --followers followers for 100 s recording every 100th step: build (imports
   included) and stepping time, this tree / the reference commit (one run each, fresh
   processes), peak memory;
5. memory against N (V of 10, 100 and --followers followers: peak RSS (VmHWM), MB per
   follower), and the part of it that is the channel's rings of packets in flight;
6. memory of a 1,000 s and a 10,000 s Table 1 flight recording nothing (peak RSS).

The machine may be shared: every ratio is of figures taken in this one run. The child
processes run with bytecode caches allowed (``PYTHONDONTWRITEBYTECODE`` removed), as a
normal installation does.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TABLE1 = REPO / "scenarios" / "paper-table1.toml"
CAMPAIGN = REPO / "scenarios" / "campaigns" / "delay-loss-limit.toml"
H = 0.01


def stats(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)}


def noise(s: dict) -> str:
    m = s["median"]
    spread = (s["max"] - s["min"]) / m * 100 if m else 0.0
    return f"median {m:.4g} (min {s['min']:.4g}, max {s['max']:.4g}, spread {spread:.0f} %)"


# --- children: one measurement in a fresh process, printed as JSON -------------------------
def peak_mb() -> float:
    """This process's peak resident memory, MB (VmHWM: unlike ru_maxrss, reset by exec)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child_formation(args: argparse.Namespace) -> None:
    start = time.perf_counter()  # the build's time includes the imports it needs
    from cosim_formation.master import Master, Recorder
    from cosim_formation.scenario.builder import build
    from cosim_formation.scenario.formations import formation_scenario, write_scenario
    from cosim_formation.scenario.loader import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        data = formation_scenario(shape="v", followers=args.followers, topology=args.topology,
                                  stop_time=args.stop_time, plant="LinearHover.fmu")
        path = write_scenario(data, Path(tmp) / "v.toml")
        loaded = load_scenario(path, fmu_dirs=[args.fmu_dir])
        flight = build(loaded)
        built = time.perf_counter() - start
        recorder = Recorder(flight.recorded_ports, every=args.every)
        master = Master(flight.diagram, step=H, recorder=recorder, check_finite=True)
        start = time.perf_counter()
        master.run(args.stop_time)
        wall = time.perf_counter() - start
        rings = channel_rings_mb(flight.channel)
    peak = peak_mb()
    print(json.dumps({"build_s": built, "step_s": wall, "maxrss_mb": peak, "rings_mb": rings}))


def channel_rings_mb(channel: object) -> float | None:
    """MB of the channel's rings of packets in flight (None: a tree without them)."""
    state = getattr(channel, "state", None)
    rings = getattr(state, "rings", None)
    if rings is None:
        return None
    arrays = [a for r in rings for a in vars(r).values()]  # every tree's Ring fields
    arrays += getattr(state, "samples", [])                # the origins' own samples
    return sum(a.nbytes for a in arrays if hasattr(a, "nbytes")) / 2**20


def child_long(args: argparse.Namespace) -> None:
    import tomllib

    from cosim_formation.master import Master, Recorder
    from cosim_formation.scenario.builder import build
    from cosim_formation.scenario.loader import scenario_from_data

    data = tomllib.loads(TABLE1.read_text(encoding="utf-8"))
    data["simulation"]["stop_time"] = args.stop_time
    loaded = scenario_from_data(data, path=TABLE1, source="long", fmu_dirs=[args.fmu_dir])
    flight = build(loaded)
    master = Master(flight.diagram, step=H, recorder=Recorder([]), check_finite=True)
    start = time.perf_counter()
    master.run(args.stop_time)
    wall = time.perf_counter() - start
    peak = peak_mb()
    print(json.dumps({"step_s": wall, "maxrss_mb": peak}))


def campaign_text(runs: int) -> str:
    text = CAMPAIGN.read_text(encoding="utf-8")
    text = text.replace('base = "../paper-table1.toml"', f'base = "{TABLE1.as_posix()}"')
    text = text.replace("runs = 3", f"runs = {runs}")
    text = text.replace("values = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0]", "values = [1.0, 3.0]")
    return text.replace("values = [0.0, 0.5, 0.8, 0.9, 0.95, 0.98]", "values = [0.0, 0.8]")


def child_campaign(args: argparse.Namespace) -> None:
    from cosim_formation.sweep import load_campaign, run_campaign

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        path.write_text(campaign_text(args.runs), encoding="utf-8")
        loaded = load_campaign(path, fmu_dirs=[args.fmu_dir])
        done: list[float] = []
        start = time.perf_counter()
        result = run_campaign(loaded, out_dir=Path(tmp) / "out", workers=0, report=False,
                              on_record=lambda _: done.append(time.perf_counter()))
        wall = time.perf_counter() - start
    # steady throughput: the runs after the first (whose one-time costs, imports and the
    # first design, a campaign of thousands of runs pays once)
    steady = (len(done) - 1) / (done[-1] - done[0]) * 60 if len(done) > 1 else None
    print(json.dumps({"runs": result.executed, "failed": result.failed, "wall_s": wall,
                      "first_run_s": done[0] - start if done else None,
                      "runs_per_min": result.executed / wall * 60,
                      "steady_runs_per_min": steady}))


# --- parent ---------------------------------------------------------------------------------
def run_child(kind: str, src: Path, env: dict, **kw: object) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", kind]
    for key, value in kw.items():
        cmd += [f"--{key.replace('_', '-')}", str(value)]
    child_env = {**env, "PYTHONPATH": str(src)}
    out = subprocess.run(cmd, capture_output=True, text=True, env=child_env, check=False)
    if out.returncode:
        raise RuntimeError(f"{kind} child failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def reference_tree(commit: str, into: Path, git: Path) -> Path:
    # git's own archive of this repository, unpacked by tar: no member filter is needed
    # (and tarfile's ``filter`` exists only from Python 3.11.4 on)
    (into / "ref").mkdir()
    archive = subprocess.run(["git", "-C", str(git), "archive", commit],
                             capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into / "ref")], input=archive, check=True)
    return into / "ref" / "src"


#: the engine's environment: this tree's variable, and the one of trees before it had one
ENGINE_ENV = {"compiled": {"COSIM_FORMATION_ENGINE": "compiled", "COSIM_FORMATION_LOOP": "on"},
              "plain": {"COSIM_FORMATION_ENGINE": "plain", "COSIM_FORMATION_LOOP": "off"}}


def table1_once(loaded: object, loop: str) -> tuple[float, float]:
    """Seconds of one ``master.run`` of Table 1 and of its steps, loop ``"on"`` or ``"off"``."""
    from cosim_formation.master import Master, Recorder
    from cosim_formation.scenario.builder import build

    engine = ENGINE_ENV["compiled" if loop == "on" else "plain"]
    os.environ.update(engine)
    try:
        flight = build(loaded)  # type: ignore[arg-type]
        master = Master(flight.diagram, step=H, recorder=Recorder(flight.recorded_ports),
                        check_finite=True)
        start = time.perf_counter()
        master.run(100.0)
        wall = time.perf_counter() - start
    finally:
        for name in engine:
            os.environ.pop(name, None)
    compiled = getattr(master, "compiled", None)  # older commits do not say which loop ran
    if compiled is not None and compiled != (loop == "on"):
        raise SystemExit(f"Table 1 did not take the {'compiled' if loop == 'on' else 'plain'}"
                         " loop")
    timings = getattr(master, "timings", None)  # older commits do not time the steps
    return wall, None if timings is None else timings["steps"]


def child_table1(args: argparse.Namespace) -> None:
    """Table 1's compiled stepping, --repeat times after a first run (this process's tree)."""
    from cosim_formation.scenario.loader import load_scenario

    loaded = load_scenario(TABLE1, fmu_dirs=[args.fmu_dir])
    table1_once(loaded, "on")
    steps = [table1_once(loaded, "on")[1] for _ in range(args.repeat)]
    if None in steps:
        print(json.dumps({"stepping_s": None, "why": "its Master does not time the steps"}))
        return
    print(json.dumps({"stepping_s": steps}))


def table1_stepping(repeat: int, fmu_dir: Path, tmp: Path) -> dict:
    """Table 1's stepping in the compiled loop and in the plain loop, and its FMUs' doStep.

    The three are taken in turn in every repeat (the machine's load drifts); the first
    compiled run, which compiles the loop's library into the empty cache, is not counted.
    """
    from cosim_formation.scenario.loader import load_scenario

    loaded = load_scenario(TABLE1, fmu_dirs=[fmu_dir])
    if loaded.scenario.simulation.stop_time != 100.0:
        raise SystemExit("Table 1 is expected to fly 100 s")
    first, _ = table1_once(loaded, "on")
    exe = c_timer_exe(tmp)
    compiled, plain, raw, runs = [], [], [], []
    for _ in range(repeat):
        run_s, steps_s = table1_once(loaded, "on")
        compiled.append(steps_s)
        runs.append(run_s)
        plain.append(table1_once(loaded, "off")[1])
        raw.append(raw_dostep(exe, fmu_dir, tmp))
    steps, plain_s, raw_s, run = stats(compiled), stats(plain), stats(raw), stats(runs)
    return {"stepping_s": steps, "plain_stepping_s": plain_s, "raw_dostep_s": raw_s,
            "run_s": run, "first_run_s": first, "ratio": steps["median"] / raw_s["median"],
            "run_ratio": run["median"] / raw_s["median"],
            "plain_ratio": plain_s["median"] / raw_s["median"]}


def c_timer_exe(tmp: Path) -> Path:
    sys.path.insert(0, str(REPO / "bench"))
    from bench_fmus import c_timer

    return c_timer(tmp)


def raw_dostep(exe: Path, fmu_dir: Path, tmp: Path) -> float:
    """Seconds of 3 x 10,000 fmi2DoStep of LinearHover from C (Table 1's three FMUs)."""
    from bench_fmus import dostep_c

    return 3 * 10_000 * dostep_c(exe, fmu_dir / "LinearHover.fmu", tmp, 10_000)


def timed(cmd: list[str], env: dict) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def end_to_end(repeat: int, env: dict, tmp: Path, fmu_dir: Path) -> dict:
    exe = str(Path(sys.executable).with_name("cosim-formation"))
    run = [exe, "run", str(TABLE1), "--out", str(tmp / "e2e"), "--no-figures",
           "--fmu-dir", str(fmu_dir)]
    imports = [sys.executable, "-c", "import numpy, fmpy"]
    cold_env = {**env, "COSIM_FORMATION_CACHE_DIR": str(tmp / "cold-cache")}
    cold = timed(run, cold_env)
    timed(run, env)  # warm the caches
    runs, base = [], []
    for _ in range(repeat):
        runs.append(timed(run, env))
        base.append(timed(imports, env))
    return {"run": stats(runs), "imports": stats(base), "cold_run_s": cold}


TARGETS = ("table1", "e2e", "campaign", "formation", "memory", "long")


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--child", choices=["formation", "long", "campaign", "table1"])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--reference", default="abb3e49")
    parser.add_argument("--followers", type=int, default=1000)
    parser.add_argument("--runs", type=int, default=2, help="repeats per campaign grid point")
    parser.add_argument("--stop-time", type=float, default=100.0)
    parser.add_argument("--every", type=int, default=100)
    parser.add_argument("--topology", default="star", help="links of the V formations")
    parser.add_argument("--fmu-dir", type=Path, default=REPO / "fmus")
    parser.add_argument("--long-stop", type=float, default=10000.0,
                        help="the long flight's stop time, s (and a tenth of it)")
    parser.add_argument("--only", default=",".join(TARGETS),
                        help=f"comma-separated targets to measure, of {','.join(TARGETS)}")
    parser.add_argument("--json", type=Path, default=REPO / "bench" / "targets.json")
    parser.add_argument("--markdown", type=Path, default=None)
    parser.add_argument("--readme", type=Path, default=None,
                        help="rewrite that file's section between <!-- bench:readme:start "
                             "--> and <!-- bench:readme:end --> (README.md)")
    parser.add_argument("--from-json", type=Path, default=None,
                        help="write --markdown / --readme from a saved --json, measuring nothing")
    parser.add_argument("--only-stepping", action="store_true",
                        help="measure the Table 1 stepping target only (--only table1)")
    parser.add_argument("--git", type=Path, default=REPO,
                        help="the repository holding --reference (default: this tree)")
    args = parser.parse_args()
    args.only = ["table1"] if args.only_stepping else [
        t.strip() for t in args.only.split(",") if t.strip()]
    unknown = sorted(set(args.only) - set(TARGETS))
    if unknown:
        parser.error(f"--only: unknown targets {unknown}; choose from {list(TARGETS)}")
    return args


def measure_table1(args: argparse.Namespace, out: dict, tmp: Path, env: dict,
                   srcs: dict) -> None:
    t1 = out["table1"] = table1_stepping(args.repeat, args.fmu_dir, tmp)
    if srcs.get("reference") is not None:  # both trees in children, taken in turn
        runs: dict[str, list[float]] = {"reference": [], "this": []}
        why = None
        for _ in range(args.repeat):
            for label, src in srcs.items():
                child = run_child("table1", src, env, repeat=1, fmu_dir=args.fmu_dir)
                why = child.get("why")
                if why is not None:
                    break
                runs[label] += child["stepping_s"]
            if why is not None:
                break
        if why is not None:
            print(f"   Table 1 stepping against {out['reference']}: not measured ({why})",
                  flush=True)
        else:
            versus = {label: stats(values) for label, values in runs.items()}
            versus["ratio"] = versus["this"]["median"] / versus["reference"]["median"]
            t1["versus_reference"] = versus
            print(f"   Table 1 stepping in fresh processes: this {noise(versus['this'])} s, "
                  f"{out['reference']} {noise(versus['reference'])} s, this / reference "
                  f"{versus['ratio']:.2f}", flush=True)
    print(f"1. Table 1 stepping, compiled loop {noise(t1['stepping_s'])} s (first run, "
          f"compiling the loop: {t1['first_run_s']:.2f} s); plain loop "
          f"{noise(t1['plain_stepping_s'])} s; raw doStep of its 3 FMUs "
          f"{noise(t1['raw_dostep_s'])} s")
    print(f"   ratio {t1['ratio']:.1f} (target <= 5); plain loop {t1['plain_ratio']:.1f}; "
          f"the whole master.run {noise(t1['run_s'])} s, ratio {t1['run_ratio']:.1f}",
          flush=True)


def measure_e2e(args: argparse.Namespace, out: dict, tmp: Path, env: dict) -> None:
    e2e = end_to_end(args.repeat, env, tmp, args.fmu_dir)
    e2e["ratio"] = e2e["run"]["median"] / e2e["imports"]["median"]
    out["end_to_end"] = e2e
    print(f"2. run --no-figures {noise(e2e['run'])} s (cold caches {e2e['cold_run_s']:.2f} s)"
          f"; import numpy, fmpy {noise(e2e['imports'])} s")
    print(f"   ratio {e2e['ratio']:.1f} (target <= 4)", flush=True)


def measure_campaign(args: argparse.Namespace, out: dict, env: dict, srcs: dict) -> None:
    camp = {label: run_child("campaign", src, env, runs=args.runs, fmu_dir=args.fmu_dir)
            for label, src in srcs.items()}
    camp["ratio_all"] = camp["this"]["runs_per_min"] / camp["reference"]["runs_per_min"]
    camp["ratio"] = camp["this"]["steady_runs_per_min"] / camp["reference"][
        "steady_runs_per_min"]
    out["campaign"] = camp
    for label in ("reference", "this"):
        c = camp[label]
        print(f"3. campaign ({label}): {c['runs']} runs in {c['wall_s']:.1f} s = "
              f"{c['runs_per_min']:.1f} runs/min, first run {c['first_run_s']:.2f} s, "
              f"then {c['steady_runs_per_min']:.1f} runs/min ({c['failed']} failed)")
    print(f"   throughput ratio after the first run {camp['ratio']:.2f}x (target >= 4), "
          f"all runs {camp['ratio_all']:.2f}x", flush=True)


def measure_formation(args: argparse.Namespace, out: dict, env: dict, srcs: dict) -> None:
    v = {label: run_child("formation", src, env, followers=args.followers, stop_time=100.0,
                          every=args.every, topology=args.topology, fmu_dir=args.fmu_dir)
         for label, src in srcs.items()}
    for key in ("step_s", "build_s"):
        v[f"ratio_{key}"] = v["this"][key] / v["reference"][key]
    total = {k: v[k]["step_s"] + v[k]["build_s"] for k in ("reference", "this")}
    v["ratio_total"] = total["this"] / total["reference"]
    out["formation"] = v
    for label in ("reference", "this"):
        r = v[label]
        print(f"4. V of {args.followers} ({label}): build {r['build_s']:.1f} s, stepping "
              f"{r['step_s']:.1f} s, peak {r['maxrss_mb']:.0f} MB")
    print(f"   ratio stepping {v['ratio_step_s']:.2f}, build {v['ratio_build_s']:.2f}, "
          f"build+stepping {v['ratio_total']:.2f} (target <= 0.6)", flush=True)


def measure_memory(args: argparse.Namespace, out: dict, env: dict, new_src: Path) -> None:
    sizes = sorted({10, 100, args.followers})
    known = out.get("formation", {}).get("this")
    runs = {n: known if known is not None and n == args.followers else
            run_child("formation", new_src, env, followers=n, stop_time=100.0,
                      every=args.every, topology=args.topology, fmu_dir=args.fmu_dir)
            for n in sizes}
    peak = {n: runs[n]["maxrss_mb"] for n in sizes}
    rings = {n: runs[n].get("rings_mb") for n in sizes}
    lo, mid, hi = sizes[0], sizes[len(sizes) // 2], sizes[-1]
    slope = (peak[hi] - peak[lo]) / (hi - lo)
    memory = {"peak_mb": peak, "rings_mb": rings, "mb_per_follower": slope,
              "middle_off_line_mb": peak[mid] - (peak[lo] + slope * (mid - lo)),
              "topology": args.topology}
    if all(r is not None for r in rings.values()):
        rest = {n: peak[n] - rings[n] for n in sizes}
        rest_slope = (rest[hi] - rest[lo]) / (hi - lo)
        memory.update(rest_mb=rest, rest_mb_per_follower=rest_slope,
                      rest_middle_off_line_mb=rest[mid] - (rest[lo] + rest_slope * (mid - lo)))
    out["memory_vs_n"] = memory
    print("5. peak memory: " + ", ".join(
        f"N={n}: {peak[n]:.0f} MB (channel rings {rings[n] or 0:.0f} MB)" for n in sizes)
        + f"; {slope:.3f} MB per follower; N={mid} is {memory['middle_off_line_mb']:+.0f} MB "
        "off the line through the ends", flush=True)
    if "rest_mb" in memory:
        print(f"   without the rings: {memory['rest_mb_per_follower']:.3f} MB per follower, "
              f"N={mid} {memory['rest_middle_off_line_mb']:+.0f} MB off the line", flush=True)


def measure_long(args: argparse.Namespace, out: dict, env: dict, new_src: Path) -> None:
    longs = {t: run_child("long", new_src, env, stop_time=t, fmu_dir=args.fmu_dir)
             for t in (args.long_stop / 10, args.long_stop)}
    out["long_flight"] = longs
    print("6. Table 1 recording nothing: " + ", ".join(
        f"{t:g} s peak {r['maxrss_mb']:.0f} MB ({r['step_s']:.1f} s)"
        for t, r in longs.items()), flush=True)


def main() -> None:
    args = parse_args()
    if args.child:
        {"formation": child_formation, "long": child_long, "campaign": child_campaign,
         "table1": child_table1}[args.child](args)
        return
    if args.from_json is not None:
        write_sections(args, json.loads(args.from_json.read_text(encoding="utf-8")))
        return
    out: dict = {"when": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
                 "cpus": os.cpu_count(), "load_1min": os.getloadavg()[0],
                 "reference": args.reference, "measured": args.only}
    with tempfile.TemporaryDirectory() as tmpname:
        tmp = Path(tmpname)
        # children write bytecode caches as a normal installation does (an environment that
        # forbids them would compile every module of the package at every start)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["COSIM_FORMATION_CACHE_DIR"] = str(tmp / "cache")
        os.environ["COSIM_FORMATION_CACHE_DIR"] = env["COSIM_FORMATION_CACHE_DIR"]
        new_src = REPO / "src"
        needs_ref = {"campaign", "formation", "table1"} & set(args.only)
        ref_src = reference_tree(args.reference, tmp, args.git) if needs_ref else None
        srcs = {"reference": ref_src, "this": new_src}
        if "table1" in args.only:
            measure_table1(args, out, tmp, env, srcs)
        if "e2e" in args.only:
            measure_e2e(args, out, tmp, env)
        if "campaign" in args.only:
            measure_campaign(args, out, env, srcs)
        if "formation" in args.only:
            measure_formation(args, out, env, srcs)
        if "memory" in args.only:
            measure_memory(args, out, env, new_src)
        if "long" in args.only:
            measure_long(args, out, env, new_src)
        out["load_1min_end"] = os.getloadavg()[0]
    out["commit"] = subprocess.run(["git", "-C", str(args.git), "rev-parse", "--short", "HEAD"],
                                   capture_output=True, text=True, check=False).stdout.strip()
    out["followers"] = args.followers
    args.json.write_text(json.dumps(out, indent=2, default=str) + "\n", encoding="utf-8")
    print(f"written {args.json}")
    write_sections(args, out)


def write_sections(args: argparse.Namespace, out: dict) -> None:
    """Write the --markdown and --readme sections of a run's results."""
    followers = int(out.get("followers", args.followers))
    if args.markdown is not None:
        write_section(args.markdown, markdown_table(out, followers=followers), marker="bench")
        print(f"written {args.markdown}")
    if args.readme is not None:
        write_section(args.readme, readme_table(out, followers=followers),
                      marker="bench:readme")
        print(f"written {args.readme}")


def _met(ok: bool) -> str:
    return "met" if ok else "**not met**"


def _range(s: dict, scale: float = 1.0, unit: str = "s") -> str:
    return (f"{s['median'] * scale:.3g} {unit} ({s['min'] * scale:.3g}-{s['max'] * scale:.3g},"
            f" n={s['n']})")


def _when(out: dict) -> str:
    load = f"{out['load_1min']:.1f}"
    if "load_1min_end" in out:
        load += f" at the start, {out['load_1min_end']:.1f} at the end"
    return (f"commit {out.get('commit', '?')}, {out['when']}, {out['cpus']} CPUs shared with "
            f"other work (load average {load})")


def target_rows(out: dict, *, followers: int) -> list[tuple[str, str, str, str, bool]]:
    """(target, measured, ratio, goal, met) of every target measured in ``out``."""
    return [row[:5] for row in labelled_rows(out, followers=followers)]


#: the README's short name of each target row, in order
SHORT = {"Table 1 stepping": "Table 1 stepping / its FMUs' own doStep",
         "same, the whole master.run": "same, the whole master.run (FMUs instantiated)",
         "same, plain loop": "same, plain loop (`--engine plain`)",
         "`run": "`run paper-table1.toml --no-figures` / `import numpy, fmpy`",
         "campaign": "campaign throughput, this / {ref}",
         "V of": "V of {n} for 100 s, stepping, this / {ref}",
         "same": "same, build + stepping"}


def labelled_rows(out: dict, *, followers: int) -> list[tuple[str, str, str, str, bool, str]]:
    """:func:`target_rows` with the README's short name of each row last."""
    rows = []
    for row in _rows(out, followers=followers):
        short = next(v for k, v in SHORT.items() if row[0].startswith(k))
        rows.append((*row, short.format(ref=out["reference"], n=followers)))
    return rows


def _rows(out: dict, *, followers: int) -> list[tuple[str, str, str, str, bool]]:
    rows = []
    ref = out["reference"]
    if "table1" in out:
        t = out["table1"]
        rows.append(("Table 1 stepping / raw doStep of its 3 FMUs",
                     f"{_range(t['stepping_s'])} / {_range(t['raw_dostep_s'], 1e3, 'ms')}",
                     f"{t['ratio']:.1f}", "<= 5", t["ratio"] <= 5))
        if "run_s" in t:
            rows.append(("same, the whole master.run (instantiating the FMUs, preparing "
                         "the loop, terminating)", f"{_range(t['run_s'])}",
                         f"{t['run_ratio']:.1f}", "", t["run_ratio"] <= 5))
        if "plain_stepping_s" in t:
            rows.append(("same, plain loop (`--engine plain`)",
                         f"{_range(t['plain_stepping_s'])} / "
                         f"{_range(t['raw_dostep_s'], 1e3, 'ms')}", f"{t['plain_ratio']:.1f}",
                         "", t["plain_ratio"] <= 5))
    if "end_to_end" in out:
        e = out["end_to_end"]
        rows.append(("`run paper-table1.toml --no-figures` / `python -c \"import numpy, "
                     "fmpy\"`", f"{_range(e['run'])} / {_range(e['imports'])}; cold caches "
                     f"{e['cold_run_s']:.2f} s", f"{e['ratio']:.1f}", "<= 4", e["ratio"] <= 4))
    if "campaign" in out:
        c = out["campaign"]
        rows.append((f"campaign throughput in process after the first run, this / {ref}",
                     f"{c['this']['steady_runs_per_min']:.1f} / "
                     f"{c['reference']['steady_runs_per_min']:.1f} runs/min (all "
                     f"{c['this']['runs']} runs, first included: "
                     f"{c['this']['runs_per_min']:.1f} / {c['reference']['runs_per_min']:.1f}"
                     f", {c['ratio_all']:.2f}x)", f"{c['ratio']:.2f}x", ">= 4x",
                     c["ratio"] >= 4))
    if "formation" in out:
        v = out["formation"]
        rows.append((f"V of {followers}, 100 s, every 100th step recorded: stepping, this / "
                     f"{ref}", f"{v['this']['step_s']:.1f} s / {v['reference']['step_s']:.1f}"
                     " s", f"{v['ratio_step_s']:.2f}", "<= 0.6", v["ratio_step_s"] <= 0.6))
        rows.append(("same, build (imports included) + stepping",
                     f"{v['this']['build_s'] + v['this']['step_s']:.1f} s / "
                     f"{v['reference']['build_s'] + v['reference']['step_s']:.1f} s",
                     f"{v['ratio_total']:.2f}", "<= 0.6", v["ratio_total"] <= 0.6))
    return rows


def markdown_table(out: dict, *, followers: int) -> str:
    rows = ["| target | measured (median, min-max over n runs) | ratio | target | |",
            "|---|---|---|---|---|"]
    rows += [f"| {a} | {b} | {c} | {d} | {_met(ok) if d else ''} |"
             for a, b, c, d, ok in target_rows(out, followers=followers)]
    lines = [f"Measured by `bench/bench_targets.py` at {_when(out)}: the noise is the min-max "
             "spread shown; only the ratios of figures taken in this one run are compared.",
             "", *rows, ""]
    if "memory_vs_n" in out:
        lines += [memory_text(out, followers=followers), ""]
    if "long_flight" in out:
        lf = out["long_flight"]
        lines += ["Long flights (Table 1 recording nothing, peak RSS): " + ", ".join(
            f"{float(k):g} s: {lf[k]['maxrss_mb']:.0f} MB in {lf[k]['step_s']:.1f} s"
            for k in sorted(lf, key=float)) + ".", ""]
    missing = [t for t in TARGETS if t not in out.get("measured", TARGETS)]
    if missing:
        lines += [f"Not measured in this run: {', '.join(missing)}.", ""]
    return "\n".join(lines)


#: memory is read as linear in N when the middle size lies within this fraction of its
#: value on the straight line through the smallest and the largest size
LINEAR_BAND = 0.10


def memory_linear(m: dict) -> tuple[bool, float]:
    """Whether peak memory is linear in N (see LINEAR_BAND), and the middle size's offset."""
    peaks = {int(n): mb for n, mb in m["peak_mb"].items()}
    sizes = sorted(peaks)
    mid = sizes[len(sizes) // 2]
    on_line = peaks[mid] - m["middle_off_line_mb"]
    offset = m["middle_off_line_mb"] / on_line
    return abs(offset) <= LINEAR_BAND, offset


def memory_text(out: dict, *, followers: int) -> str:
    m = out["memory_vs_n"]
    linear, offset = memory_linear(m)
    peaks = ", ".join(f"N={n}: {mb:.0f} MB" for n, mb in sorted(
        m["peak_mb"].items(), key=lambda kv: int(kv[0])))
    text = (f"Memory against N (peak RSS of a fresh process, {m.get('topology', 'star')} V "
            f"formations, 100 s, every 100th step recorded): {peaks}; "
            f"{m['mb_per_follower']:.3f} MB per follower, the middle size "
            f"{m['middle_off_line_mb']:+.0f} MB ({offset:+.0%}) off the straight line "
            f"through the ends: linear {_met(linear)} (within {LINEAR_BAND:.0%}).")
    if "rest_mb" in m:
        rings = ", ".join(f"{float(mb):.0f}" for _, mb in sorted(
            m["rings_mb"].items(), key=lambda kv: int(kv[0])))
        text += (f" Of it the channel's rings of packets in flight: {rings} MB; the rest "
                 f"grows by {m['rest_mb_per_follower']:.3f} MB per follower, the middle size "
                 f"{m['rest_middle_off_line_mb']:+.0f} MB off the line.")
    if "formation" in out:
        v = out["formation"]
        text += (f" Peak RSS of the reference commit's V of {followers}: "
                 f"{v['reference']['maxrss_mb']:.0f} MB, this tree's: "
                 f"{v['this']['maxrss_mb']:.0f} MB.")
    return text


def readme_table(out: dict, *, followers: int) -> str:
    """The README's short section: one row per target, one line on the noise."""
    rows = ["| target | this run | goal | |", "|---|---|---|---|"]
    rows += [f"| {short} | {c} | {d} | {_met(ok) if d else ''} |"
             for _, _, c, d, ok, short in labelled_rows(out, followers=followers)]
    if "memory_vs_n" in out:
        m = out["memory_vs_n"]
        rest = m.get("rest_mb_per_follower")
        rows.append("| memory of a V against N | "
                    f"{m['mb_per_follower']:.2f} MB per follower"
                    + (f" ({rest:.2f} without the channel's rings)" if rest
                       is not None else "") + f" | linear | {_met(memory_linear(m)[0])} |")
    if "long_flight" in out:
        lf = out["long_flight"]
        a, b = (lf[k]["maxrss_mb"] for k in sorted(lf, key=float))
        rows.append(f"| memory of a 1,000 s / 10,000 s flight | {a:.0f} / {b:.0f} MB | flat | "
                    f"{_met(b <= a * 1.1)} |")
    return "\n".join([
        *rows, "",
        f"One run of `bench/bench_targets.py` ({_when(out)}); the same figure varies by tens "
        "of percent between runs on a shared machine, so only ratios taken in one run are "
        "compared. Details and the levers: [performance.md](docs/performance.md).", ""])


def write_section(path: Path, body: str, *, marker: str) -> None:
    """Replace the text between ``<!-- {marker}:start -->`` and ``<!-- {marker}:end -->``."""
    text = path.read_text(encoding="utf-8")
    start, end = f"<!-- {marker}:start -->\n", f"<!-- {marker}:end -->"
    if start not in text or end not in text:
        raise SystemExit(f"{path}: no {start.strip()} ... {end} section to rewrite")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    path.write_text(head + start + body + end + tail, encoding="utf-8")


if __name__ == "__main__":
    main()
