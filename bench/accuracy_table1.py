"""Accuracy of the Table 1 co-simulation against the continuous closed loop.

Flies ``scenarios/paper-table1.toml`` (100 s, LinearHover plants, or the FMUs of
``--plant``) at every step of ``--steps`` with both master algorithms, compares each
flight with the continuous reference, and prints, as Markdown,

- the table of the largest position error against the continuous loop per step;
- the observed order per algorithm;
- the largest error at h = 10 ms and the step that makes it smaller than 1 mm (the
  largest studied step that does, and the one the observed order predicts).

With ``--figure PATH`` it also draws the log-log figure there (docs/figures/ holds the
one of the default run). The fine steps cost most: 0.5 ms is 200,000 steps per flight.

usage: python bench/accuracy_table1.py [--steps H ...] [--plant NAME] [--figure PATH]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cosim_formation.accuracy.convergence import figure, run_study, step_for
from cosim_formation.scenario.loader import load_scenario
from cosim_formation.scenario.swap import with_plants

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "paper-table1.toml"
STEPS = (0.02, 0.01, 0.005, 0.0025, 0.001, 0.0005)
ALGORITHMS = ("jacobi", "gauss-seidel")
TARGET = 1e-3
PAPER_STEP = 0.01


def main() -> None:
    """Run the study and print its numbers."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=float, nargs="+", default=list(STEPS))
    parser.add_argument("--plant", default=None,
                        help="fly every vehicle on this FMU of fmus/ (e.g. Nonlinear.fmu)")
    parser.add_argument("--figure", type=Path, default=None)
    args = parser.parse_args()
    loaded = load_scenario(SCENARIO, fmu_dirs=[REPO / "fmus"])
    if args.plant is not None:
        loaded = with_plants(loaded, {v.name: args.plant for v in loaded.scenario.vehicles},
                             fmu_dirs=[REPO / "fmus"])
    start = time.perf_counter()
    study = run_study(loaded, steps=args.steps, algorithms=ALGORITHMS)
    wall = time.perf_counter() - start
    print(f"{SCENARIO.name}, {study.plant} plant, {study.stop_time:g} s; study {wall:.0f} s "
          f"(reference {study.reference_wall_time:.1f} s)\n")
    print("| h [s] | " + " | ".join(f"{a}: error [mm] (vehicle, t [s]) | order"
                                    for a in ALGORITHMS) + " |")
    print("|---" * (1 + 2 * len(ALGORITHMS)) + "|")
    rows = {a: study.rows_of(a) for a in ALGORITHMS}
    for i, h in enumerate(sorted(set(args.steps), reverse=True)):
        cells = []
        for a in ALGORITHMS:
            r = rows[a][i]
            order = "" if r.order_reference is None else f"{r.order_reference:.3f}"
            cells.append(f"{1e3 * r.error_reference:.4f} ({r.vehicle_reference}, "
                         f"{r.time_reference:g}) | {order}")
        print(f"| {h:g} | " + " | ".join(cells) + " |")
    print()
    for a in ALGORITHMS:
        target = step_for(study, a, target=TARGET)
        at_paper = [r for r in rows[a] if abs(r.step - PAPER_STEP) < 1e-12]
        paper = (f"{1e3 * at_paper[0].error_reference:.3f} mm ({at_paper[0].vehicle_reference}"
                 f", t = {at_paper[0].time_reference:g} s)" if at_paper else "not studied")
        studied = target["studied"]
        print(f"- {a}: observed order {target['observed_order']:.3f}; at h = 10 ms the "
              f"largest position error is {paper}; error < 1 mm from h = "
              f"{'none studied' if studied is None else f'{studied:g} s'} "
              f"(smallest studied {target['smallest_studied']:g} s: "
              f"{1e3 * target['error_at_smallest']:.4f} mm); the observed order predicts "
              f"h = {_ms(target['extrapolated'])}")
    if args.figure is not None:
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        figure(study, args.figure)
        print(f"\nfigure: {args.figure}")


def _ms(step: float | None) -> str:
    return "nothing (no convergence)" if step is None else f"{1e3 * step:.2f} ms"


if __name__ == "__main__":
    main()
