"""The three leader designs compared on the paper's design and on Table 1.

Usage: python bench/leader_design.py [--fmu-dir DIR]

Without --fmu-dir the plant FMUs are built into a temporary folder first. For each
``[design] leader_method`` (per-axis, appendix, tits-yang) it prints the leader's poles
against the Appendix's, its gain, the closed-loop norms that involve the command, and what
Table 1 (``scenarios/paper-table1.toml``) flies: the leader's error to the command at
100 s (the lag of the y ramp, the z offset), the 90 % rise times of its x and z steps, how
far its path is from the printed gain's, and the followers' formation errors. Then the
shares of the Appendix closed loop's modes in the four chains of eq. (2), which place the
poles of the per-axis design. docs/leader-design.md quotes this output.
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path

import numpy as np

from cosim_formation.control import analyze, design_leader, linear_model
from cosim_formation.control.leader import LEADER_METHODS
from cosim_formation.control.paper import PAPER_LEADER_GAIN, PAPER_LEADER_POLES
from cosim_formation.control.properties import pole_errors
from cosim_formation.report.summary import summarize
from cosim_formation.scenario.flying import fly_run
from cosim_formation.scenario.loader import load_scenario

REPO = Path(__file__).resolve().parents[1]
TABLE1 = REPO / "scenarios" / "paper-table1.toml"
CHAINS = {"x-theta": [0, 1, 8, 9], "y-phi": [2, 3, 10, 11], "z": [4, 5], "psi": [6, 7]}
COMMANDED = ("r -> dY", "r -> e_y", "[U, r] -> dY", "U -> dY")


def fly_table1(method: str, fmu_dir: Path, tmp: Path) -> tuple[object, dict]:
    """Fly Table 1 with ``[design] leader_method = method``; the record and summary."""
    text = TABLE1.read_text(encoding="utf-8")
    if re.search(r"^\[design\]", text, flags=re.MULTILINE):
        raise SystemExit(f"{TABLE1} has a [design] table: this script adds its own")
    path = tmp / f"table1-{method}.toml"
    path.write_text(text + f'\n[design]\nleader_method = "{method}"\n', encoding="utf-8")
    loaded = load_scenario(path, fmu_dirs=[fmu_dir])
    result = fly_run(loaded)
    if result.error is not None:
        raise SystemExit(f"Table 1 with {method}: {result.error}")
    return result.record, summarize(result.record, metrics=result.metrics,
                                    settle_time=loaded.scenario.settle_time, channel=None,
                                    wall_time=result.wall_time, complete=True)


def rise_time(t: np.ndarray, y: np.ndarray, start: float, target: float) -> float:
    """First time y covers 90 % of the way from start to target, s."""
    return float(t[np.argmax((y - start) / (target - start) >= 0.9)])


def print_design(method: str) -> None:
    model = linear_model(mass=2.0)
    leader = design_leader(model, method=method)
    data = analyze(leader_method=method).to_dict()
    norms = data["closed_loop"]["candidates"]
    print(f"## {method}")
    print(f"poles vs the Appendix's: largest distance "
          f"{pole_errors(leader.poles, PAPER_LEADER_POLES).max():.2g}")
    print(f"||G_L||_inf = {data['leader']['G_L_hinf_norm']:.4f} at "
          f"{data['leader']['G_L_peak_frequency']:.4f} rad/s")
    print("closed loop: " + ", ".join(
        f"{name} {norms[name]['hinf_norm_db']:.2f} dB" for name in COMMANDED))
    with np.printoptions(precision=4, suppress=True, linewidth=120):
        print(f"K_L =\n{leader.K}")


def print_flight(method: str, record: object, summary: dict, appendix: np.ndarray) -> None:
    t = record.time
    leader = record.positions("leader")
    r = np.column_stack([record.signals[f"leader.r_{a}"] for a in "xyz"])
    end = r[-1] - leader[-1]
    print(f"leader at 100 s: command - position = x {end[0] * 100:.2f} cm, "
          f"y {end[1] * 100:.2f} cm (ramp lag), z {end[2] * 100:.2f} cm")
    print(f"leader 90 % rise: x {rise_time(t, leader[:, 0], 0.1, 0.4):.1f} s, "
          f"z {rise_time(t, leader[:, 2], 0.1, 0.4):.1f} s")
    gap = np.abs(leader - appendix).max(axis=0) * 100
    print(f"leader path - the printed gain's: largest x {gap[0]:.2f} cm, y {gap[1]:.2f} cm, "
          f"z {gap[2]:.2f} cm")
    for name, f in summary["followers"].items():
        print(f"{name}: formation error after 20 s RMS {f['rms_after_settle'] * 100:.3f} cm, "
              f"max {f['max_after_settle'] * 100:.2f} cm, final "
              f"{f['final_error_norm'] * 100:.3f} cm")


def print_mode_shares() -> None:
    model = linear_model(mass=2.0)
    values, vectors = np.linalg.eig(model.A - model.B @ PAPER_LEADER_GAIN)
    print("## modes of the printed gain's closed loop, share of |v|^2 per chain")
    for i in np.argsort(values.real):
        if values[i].imag < 0:
            continue
        share = np.abs(vectors[:, i]) ** 2 / np.sum(np.abs(vectors[:, i]) ** 2)
        print(f"{values[i].real:+.4f}{values[i].imag:+.4f}j: " + ", ".join(
            f"{c} {share[s].sum():.0%}" for c, s in CHAINS.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        fmu_dir = args.fmu_dir
        if fmu_dir is None:
            from cosim_formation.export import build_fmus

            fmu_dir = tmp / "fmus"
            build_fmus(out_dir=fmu_dir, modelica_dir=REPO / "modelica")
        flights = {m: fly_table1(m, fmu_dir, tmp) for m in LEADER_METHODS}
    appendix = flights["appendix"][0].positions("leader")
    for method in LEADER_METHODS:
        print_design(method)
        print_flight(method, *flights[method], appendix)
        print()
    print_mode_shares()


if __name__ == "__main__":
    main()
