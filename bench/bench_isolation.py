"""The cost of running FMUs in host processes of their own, measured in one run.

Usage: .venv/bin/python bench/bench_isolation.py [--repeat 5] [--markdown docs/performance.md]

Prints (medians over --repeat, min-max as the noise):

1. Table 1 stepping (``Master.timings["steps"]`` of scenarios/paper-table1.toml, the
   compiled loop, 10,000 steps of its three plant FMUs): every plant in this process (the
   default for the package's own FMUs) against every plant in a host process of its own
   (``ExecutionPolicy(isolation="all")``), and the same without the steps of the hosts
   posted together, taken in turn in each repeat; the recorded values of the first two
   are compared bit for bit;
2. one fmi2DoStep of LinearHover called from C (``bench/dostep_timer.c``, no Python in the
   loop) on the FMU's own binary and on its proxy (one host round trip each: the inputs,
   the step and the outputs together); their difference is the cost of the round trip;
3. one empty round trip (``cosim_proxy_ping``);
4. the same three with both sides spinning for a reply before they sleep
   (``SPIN_VARIANT``), to show what the default (sleep at once) gives up and why.

--markdown docs/performance.md rewrites the part of that file between
``<!-- bench:isolation:start -->`` and ``<!-- bench:isolation:end -->``.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TABLE1 = REPO / "scenarios" / "paper-table1.toml"
STEPS = 10_000
#: both sides spin this long for the other before they sleep (the variant of item 4), s
SPIN_VARIANT = {"spin": 50e-6, "host_spin": 50e-6}


def stats(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "n": len(values)}


def table1_once(loaded: object, isolation: str, *, post: bool = True) -> tuple[float, object]:
    """Seconds of Table 1's steps, and its recorded values, with this isolation rule.

    ``post`` False: the compiled loop is not given the proxies' ``cosim_proxy_step_post``,
    so it makes the isolated FMUs' round trips one after another.
    """
    from cosim_formation.fmu.isolation import host
    from cosim_formation.master import Master, Recorder
    from cosim_formation.policy import ExecutionPolicy
    from cosim_formation.scenario.builder import build

    policy = ExecutionPolicy(isolation=isolation)
    flight = build(loaded, policy=policy)
    master = Master(flight.diagram, step=0.01, recorder=Recorder(flight.recorded_ports),
                    check_finite=True, policy=policy)
    original = host.Host.__init__
    if not post:
        def no_post(self: host.Host, dll: object) -> None:
            original(self, dll)
            self.step_post = None

        host.Host.__init__ = no_post  # type: ignore[method-assign]
    try:
        result = master.run(100.0)
    finally:
        host.Host.__init__ = original  # type: ignore[method-assign]
    if not master.compiled:
        raise SystemExit("Table 1 did not take the compiled loop")
    where = {b.get("isolation") for n, b in master.provenance.blocks.items()
             if n.endswith("__plant")}
    expected = {"process" if isolation == "all" else "none"}
    if where != expected:
        raise SystemExit(f"Table 1's plants ran {where}, expected {expected}")
    return master.timings["steps"], result.values


def proxy_library(fmu: Path) -> tuple[Path, Path, str]:
    """The FMU's own binary, its proxy's binary (in a proxy folder) and its GUID."""
    from cosim_formation.fmu import extracted
    from cosim_formation.fmu.description import load_description
    from cosim_formation.fmu.isolation import proxy_folder
    from cosim_formation.fmu.platform import fmi2_platform

    md = load_description(fmu)
    unzip, _ = extracted.acquire(fmu, shareable=False)
    folder = proxy_folder(unzip, md, "cs", timeout=60.0)
    name = f"{md.coSimulation.modelIdentifier}.so"
    return (Path(unzip) / "binaries" / fmi2_platform() / name,
            Path(folder) / "binaries" / fmi2_platform() / name, md.guid)


def dostep_ns(exe: Path, library: Path, guid: str, refs: list[str], n: int) -> float:
    out = subprocess.run([str(exe), str(library), guid, "0.01", str(n), *refs],
                         capture_output=True, text=True, check=True)
    return float(out.stdout)


def ping_us(fmu: Path, n: int) -> float:
    """Microseconds of one empty round trip to an isolated LinearHover's host."""
    from cosim_formation.fmu import extracted
    from cosim_formation.fmu.description import load_description
    from cosim_formation.fmu.isolation import Isolation
    from cosim_formation.fmu.slave_factory import make_slave

    md = load_description(fmu)
    unzip, release = extracted.acquire(fmu, shareable=False)
    slave = make_slave(block="ping", description=md, unzip_dir=unzip,
                       isolation=Isolation(fmu=fmu.name))
    slave.instantiate()
    try:
        assert slave.host is not None and slave.fmu is not None
        seconds = slave.host.ping(ctypes.c_void_p(slave.fmu.component).value or 0, n)
    finally:
        slave.free()
        release()
    return seconds / n * 1e6


def measure(repeat: int, fmu_dir: Path, tmp: Path, *, spin: dict | None) -> dict:
    from cosim_formation.fmu.isolation import folder
    from cosim_formation.scenario.loader import load_scenario

    sys.path.insert(0, str(REPO / "bench"))
    from bench_fmus import INPUTS, c_timer

    saved = dict(folder.SPIN)
    if spin is not None:
        folder.SPIN.update(spin)
    try:
        loaded = load_scenario(TABLE1, fmu_dirs=[fmu_dir])
        table1_once(loaded, "none")
        table1_once(loaded, "all")  # the first runs build the loop, the host and the proxy
        exe = c_timer(tmp)
        fmu = fmu_dir / "LinearHover.fmu"
        own, proxy, guid = proxy_library(fmu)
        import fmpy

        md = fmpy.read_model_description(str(fmu))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        refs = [f"{vr[k]}={v}" for k, v in INPUTS.items()]
        inside, isolated, serial, raw, via, pings, same = [], [], [], [], [], [], True
        for _ in range(repeat):
            steps_in, values_in = table1_once(loaded, "none")
            steps_iso, values_iso = table1_once(loaded, "all")
            inside.append(steps_in)
            isolated.append(steps_iso)
            serial.append(table1_once(loaded, "all", post=False)[0])
            same = same and values_in.tobytes() == values_iso.tobytes()
            raw.append(dostep_ns(exe, own, guid, refs, STEPS) / 1e3)
            via.append(dostep_ns(exe, proxy, guid, refs, STEPS) / 1e3)
            pings.append(ping_us(fmu, STEPS))
    finally:
        folder.SPIN.clear()
        folder.SPIN.update(saved)
    a, b = stats(inside), stats(isolated)
    return {"inside_s": a, "isolated_s": b, "ratio": b["median"] / a["median"],
            "serial_s": stats(serial),
            "identical": same, "dostep_us": stats(raw), "proxy_dostep_us": stats(via),
            "ping_us": stats(pings),
            "per_step_us": (b["median"] - a["median"]) / STEPS / 3 * 1e6}


def load_average() -> str:
    try:
        return ", ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "?"


def _r(s: dict, unit: str, scale: float = 1.0) -> str:
    return (f"{s['median'] * scale:.3g} {unit} ({s['min'] * scale:.3g}-"
            f"{s['max'] * scale:.3g}, n={s['n']})")


def markdown(out: dict) -> str:
    d, v = out["default"], out["spin"]
    rows = [
        "| measurement | sleep at once (the default) | both sides spin 50 us first |",
        "|---|---|---|",
        f"| Table 1 stepping, plants in this process | {_r(d['inside_s'], 's')} | "
        f"{_r(v['inside_s'], 's')} |",
        f"| Table 1 stepping, every plant in a host process | {_r(d['isolated_s'], 's')} | "
        f"{_r(v['isolated_s'], 's')} |",
        f"| ratio (goal: within 3x) | {d['ratio']:.1f}x | {v['ratio']:.1f}x |",
        f"| the same, the hosts' steps not posted together (one round trip after another) | "
        f"{_r(d['serial_s'], 's')} | {_r(v['serial_s'], 's')} |",
        f"| the same recorded values, bit for bit | {'yes' if d['identical'] else 'NO'} | "
        f"{'yes' if v['identical'] else 'NO'} |",
        f"| cost of isolation per plant and step (Table 1) | {d['per_step_us']:.1f} us | "
        f"{v['per_step_us']:.1f} us |",
        f"| one fmi2DoStep of LinearHover from C, its own binary | {_r(d['dostep_us'], 'us')} "
        f"| {_r(v['dostep_us'], 'us')} |",
        f"| the same through its proxy: one round trip | {_r(d['proxy_dostep_us'], 'us')} | "
        f"{_r(v['proxy_dostep_us'], 'us')} |",
        f"| one empty round trip (cosim_proxy_ping) | {_r(d['ping_us'], 'us')} | "
        f"{_r(v['ping_us'], 'us')} |",
    ]
    when = (f"Measured by `bench/bench_isolation.py --repeat {out['repeat']}` on "
            f"{out['when']}, {out['cpus']} CPUs shared with other work (load average "
            f"{out['load_start']} at the start, {out['load_end']} at the end).")
    return "\n".join([when, "", *rows, ""]) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--markdown", type=Path, default=None)
    args = parser.parse_args()
    from cosim_formation.export import build_fmus

    out: dict = {"repeat": args.repeat, "cpus": os.cpu_count(), "load_start": load_average(),
                 "when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    with tempfile.TemporaryDirectory(prefix="bench-isolation-") as tmp:
        fmu_dir = Path(tmp) / "fmus"
        build_fmus(out_dir=fmu_dir, modelica_dir=REPO / "modelica", models=["LinearHover"])
        out["default"] = measure(args.repeat, fmu_dir, Path(tmp), spin=None)
        out["spin"] = measure(args.repeat, fmu_dir, Path(tmp), spin=SPIN_VARIANT)
    out["load_end"] = load_average()
    text = markdown(out)
    print(text)
    if args.markdown is not None:
        sys.path.insert(0, str(REPO / "bench"))
        from bench_targets import write_section

        write_section(args.markdown, text, marker="bench:isolation")


if __name__ == "__main__":
    main()
