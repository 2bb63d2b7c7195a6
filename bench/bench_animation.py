"""Benchmark of the animation: ``run --animate`` of the paper's Table 1 (100 frames).

Flies Table 1 once, then writes its animation ``--repeat`` times (the GIF, and the MP4
too when ffmpeg is installed) and prints the median seconds of :func:`animate`, the
number the command prints; the target is at most 10 s.

usage: python bench/bench_animation.py [--repeat N] [--fmu-dir DIR] [--no-mp4]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from matplotlib import animation

from cosim_formation.export import build_fmus
from cosim_formation.report.animation import animate, schedules
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.flying import fly

REPO = Path(__file__).resolve().parents[1]
#: seconds the animation of Table 1 may take
TARGET = 10.0


def main() -> None:
    """Fly Table 1, time its animation, print the median."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed writes (default 3)")
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="folder with the plant FMUs (default: built afresh)")
    parser.add_argument("--no-mp4", action="store_true", help="the GIF only")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmus = args.fmu_dir
        if fmus is None:
            fmus = Path(tmp) / "fmus"
            build_fmus(out_dir=fmus, modelica_dir=REPO / "modelica")
        loaded = load_scenario("paper-table1", fmu_dirs=[fmus])
        record, _, _, error = fly(loaded)
        assert error is None, error
        mp4 = not args.no_mp4 and animation.writers.is_available("ffmpeg")
        seconds = []
        for i in range(args.repeat):
            out = Path(tmp) / f"out{i}"
            out.mkdir()
            written = animate(record, schedules(loaded.scenario), out, mp4=mp4)
            seconds.append(written.seconds)
    median = statistics.median(seconds)
    files = "GIF and MP4" if mp4 else "GIF"
    print(f"Table 1 animation ({written.frames} frames, {files}): median {median:.2f} s of "
          f"{args.repeat} (each: {', '.join(f'{s:.2f}' for s in seconds)}); target "
          f"<= {TARGET:g} s: {'met' if median <= TARGET else 'NOT met'}")


if __name__ == "__main__":
    main()
