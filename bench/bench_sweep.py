"""Runs per minute of a campaign: in process, and on a local Dask cluster of 1 and 2 workers.

Each run is the paper's Table 1 flight (scenarios/paper-table1.toml) with a random loss
probability on every link, shortened to --stop-time seconds. The figures are the whole
call (cluster start included) and the steady rate (from the first finished run to the
last). Usage: .venv/bin/python bench/bench_sweep.py [--runs 24] [--stop-time 50]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from cosim_formation.sweep import load_campaign, run_campaign

REPO = Path(__file__).resolve().parents[1]


def campaign_text(*, runs: int, stop_time: float) -> str:
    base = (REPO / "scenarios" / "paper-table1.toml").as_posix()
    return f"""title = "benchmark"
base = "{base}"
runs = {runs}
seed = 1
[set]
"simulation.stop_time" = {stop_time}
[[parameters]]
name = "loss"
key = "links[*].loss"
kind = "uniform"
low = 0.0
high = 0.9
"""


def measure(loaded, out: Path, *, workers: int) -> tuple[float, float, int]:
    times: list[float] = []
    start = time.perf_counter()
    result = run_campaign(loaded, out_dir=out, workers=workers, report=False,
                          on_record=lambda _: times.append(time.perf_counter()))
    total = time.perf_counter() - start
    steady = (len(times) - 1) / (times[-1] - times[0]) * 60 if len(times) > 1 else 0.0
    return result.executed / total * 60, steady, result.failed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=24)
    parser.add_argument("--stop-time", type=float, default=50.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.toml"
        path.write_text(campaign_text(runs=args.runs, stop_time=args.stop_time),
                        encoding="utf-8")
        loaded = load_campaign(path)
        print(f"{args.runs} runs of {args.stop_time:g} s ({round(args.stop_time / 0.01)} "
              "steps of 10 ms) each")
        print(f"{'executor':<22} {'runs/min (whole call)':>22} {'runs/min (steady)':>18}")
        for label, workers in (("in process (no Dask)", 0), ("Dask, 1 worker", 1),
                               ("Dask, 2 workers", 2)):
            whole, steady, failed = measure(loaded, Path(tmp) / f"w{workers}",
                                            workers=workers)
            note = f"  ({failed} failed)" if failed else ""
            print(f"{label:<22} {whole:>22.1f} {steady:>18.1f}{note}")


if __name__ == "__main__":
    main()
