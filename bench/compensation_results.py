"""Delay compensation on the paper's scenarios, where it stops being exact, and its analysis.

Flies Table 1, its alternative command and the scenarios of Figs. 6, 8 and 9 with every
compensation mode (none, velocity, model) and prints, per scenario, follower and mode, the
formation error |p_F - p_L - d| after the settle time (RMS, max) and at the end (cm), and
the best mode on Table 1 (smallest RMS after settling, the larger of the two followers).
Then the studies of where each mode stops being exact, on Table 1 without its wind gusts
(each alone): a step of the command at 60 s, a wind gust on the leader at 60 s, a
constant input disturbance on the leader from 60 s, and every vehicle on the HighFidelity
plant (designs on eq. (2), then from the plant): per mode the largest miss of the
predicted leader position |p^_L - p_L| after 20 s and the follower's formation errors.
Last the frequency response of the formation error per metre of leader motion (analysis).

Writes docs/figures/compensation-separations.png (Table 1, per mode) and
docs/figures/compensation-frequency.png. Usage (from the repository, FMUs in fmus/):

    .venv/bin/python bench/compensation_results.py [--out-figures docs/figures]
"""

from __future__ import annotations

import argparse
import copy
import tomllib
from pathlib import Path

import numpy as np

from cosim_formation.control import analyze
from cosim_formation.control.compensation import MODES
from cosim_formation.control.compensation_analysis import error_gain
from cosim_formation.report import formation_error
from cosim_formation.scenario.flying import fly_run
from cosim_formation.scenario.loader import scenario_from_data

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
FLOWN = ("paper-table1", "paper-table1-alt-command", "paper-fig6-geometry-switch",
         "paper-fig8-sine", "paper-fig9-extended")
FOLLOWERS = ("follower1", "follower2")


def scenario_data(name: str) -> dict:
    return tomllib.loads((SCENARIOS / f"{name}.toml").read_text(encoding="utf-8"))


def flown(data: dict, mode: str, *, plant: str | None = None, method: str = "paper"):
    data = copy.deepcopy(data)
    data.setdefault("design", {}).update(compensation=mode, method=method)
    if plant is not None:
        for v in data["vehicles"]:
            v["plant"] = plant
    loaded = scenario_from_data(data, path=SCENARIOS / "study.toml", source="study")
    result = fly_run(loaded)
    if result.error is not None:
        raise RuntimeError(result.error)
    return result, loaded.scenario.report.settle_time


def errors_cm(result) -> dict[str, tuple[float, float, float]]:
    """RMS and max after the settle time and final formation error per follower, cm."""
    out = {}
    for f in FOLLOWERS:
        m = result.metrics["followers"][f]
        out[f] = (100 * m["rms_after_settle"], 100 * m["max_after_settle"],
                  100 * m["final_error_norm"])
    return out


def prediction_miss_cm(record, follower: str, *, after: float) -> float:
    late = record.time >= after - 1e-9
    leader = record.positions("leader")
    if f"{follower}.leader_pred_x" in record.signals:
        guess = record.stack(follower, ("leader_pred_x", "leader_pred_y", "leader_pred_z"))
    else:
        guess = record.stack(follower, ("leader_x", "leader_y", "leader_z"))
    return 100 * float(np.linalg.norm(guess[late] - leader[late], axis=1).max())


def results_table() -> dict:
    print("## Formation error after the settle time: RMS / max, and final (cm)\n")
    print("| scenario | mode | follower 1 RMS / max / final | follower 2 RMS / max / final |")
    print("|---|---|---|---|")
    kept = {}
    for name in FLOWN:
        data = scenario_data(name)
        for mode in MODES:
            result, _ = flown(data, mode)
            record, e = result.record, errors_cm(result)
            cells = [" / ".join(f"{v:.3f}" for v in e[f]) for f in FOLLOWERS]
            print(f"| {name} | {mode} | {cells[0]} | {cells[1]} |")
            if name == "paper-table1":
                kept[mode] = (record, e)
    def rms(mode: str) -> float:  # the larger of the followers' RMS after settling, cm
        return max(kept[mode][1][f][0] for f in FOLLOWERS)

    best = min(MODES, key=rms)
    print("\nTable 1 RMS after settling, larger follower (cm): "
          + ", ".join(f"{m} {rms(m):.6f}" for m in MODES))
    print(f"best mode on Table 1 (smallest RMS after settling): {best}")
    chosen = scenario_data("paper-table1-compensated").get("design", {}).get("compensation")
    print(f"paper-table1-compensated.toml flies {chosen!r}"
          + ("" if chosen == best else f": NOT the best mode {best!r}"))
    for f in FOLLOWERS:
        ratio = kept["none"][1][f][2] / kept[best][1][f][2]
        print(f"{f}: final error {kept['none'][1][f][2]:.3f} cm -> {kept[best][1][f][2]:.4f} "
              f"cm ({ratio:.1f}x smaller)")
    return kept


def studies() -> None:
    base = scenario_data("paper-table1")
    base["disturbances"].pop("output")
    step = copy.deepcopy(base)
    step["command"]["x"].append({"kind": "step", "value": 0.2, "start": 60.0})
    gust = copy.deepcopy(base)
    gust["disturbances"]["output"] = [{"vehicle": "leader", "value": [0.0, 0.05, 0.0],
                                       "start": 60.0}]
    push = copy.deepcopy(base)
    push["disturbances"]["input"].append({"vehicle": "leader",
                                          "value": [0.02, 0.0, 0.0, 0.002], "start": 60.0})
    cases = [("Table 1 without gusts", base, {}),
             ("command step +20 cm in x at 60 s", step, {}),
             ("wind gust on the leader, +5 cm in y at 60 s", gust, {}),
             ("input disturbance on the leader from 60 s (0.02 N, 0.002 rad/s^2 roll)", push,
              {}),
             ("HighFidelity plants, design on eq. (2)", base, {"plant": "HighFidelity.fmu"}),
             ("HighFidelity plants, design from the plants", base,
              {"plant": "HighFidelity.fmu", "method": "from-plant"})]
    print("\n## Where each mode stops being exact (Table 1 without the wind gusts)\n")
    print("Largest miss of the leader's position used by the follower, |p^_L - p_L|, after "
          "20 s (after 35 s follower 1's data is relayed, 3 s old); formation error "
          "RMS / max after 20 s (cm).\n")
    print("| case | mode | miss f1 / f2 | follower 1 RMS / max | follower 2 RMS / max |")
    print("|---|---|---|---|---|")
    for label, data, options in cases:
        for mode in MODES:
            result, settle = flown(data, mode, **options)
            record, e = result.record, errors_cm(result)
            miss = [prediction_miss_cm(record, f, after=settle) for f in FOLLOWERS]
            print(f"| {label} | {mode} | {miss[0]:.3f} / {miss[1]:.3f} | "
                  f"{e['follower1'][0]:.3f} / {e['follower1'][1]:.3f} | "
                  f"{e['follower2'][0]:.3f} / {e['follower2'][1]:.3f} |")


def figure_separations(kept: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    styles = {"none": ("0.4", "-"), "velocity": ("tab:orange", "--"), "model": ("tab:blue", "-")}
    for col, f in enumerate(FOLLOWERS):
        for mode, (record, _) in kept.items():
            colour, line = styles[mode]
            sep = record.positions(f)[:, 1] - record.positions("leader")[:, 1]
            axes[0, col].plot(record.time, 100 * sep, line, color=colour, lw=1.1, label=mode)
            err = np.linalg.norm(formation_error(record, f), axis=1)
            axes[1, col].semilogy(record.time, np.maximum(100 * err, 1e-4), line,
                                  color=colour, lw=1.1, label=mode)
        record = kept["none"][0]
        axes[0, col].plot(record.time, 100 * record.get(f, "d_y"), ":", color="k", lw=1,
                          label="desired")
        axes[0, col].set_title(f"{f}: y separation p_F - p_L (cm)")
        axes[1, col].set_title(f"{f}: formation error |p_F - p_L - d| (cm)")
        axes[1, col].set_xlabel("t (s)")
        axes[0, col].set_ylim(100 * np.min(record.get(f, "d_y")) - 6,
                              100 * np.max(record.get(f, "d_y")) + 4)
        axes[1, col].set_ylim(1e-2, 30)
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="lower left", fontsize=8)
    fig.suptitle("Table 1 flown with each delay compensation mode")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")


def frequency(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    follower = analyze().follower
    w = np.logspace(-3, 1, 200)
    print("\n## Formation error per metre of leader motion along y (analysis)\n")
    picks = [0.01, 0.1, 0.3, 1.0]
    print("| delay | mode | " + " | ".join(f"w = {p} rad/s" for p in picks) + " |")
    print("|---|---|" + "---|" * len(picks))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    crossings: list[str] = []
    for ax, delay in zip(axes, (1.0, 3.0), strict=True):
        for mode, colour in zip(MODES, ("0.4", "tab:orange", "tab:blue"), strict=True):
            gain = error_gain(follower, mode=mode, delay=delay, omega=w)
            ax.loglog(w, gain, color=colour, label=mode)
            at = error_gain(follower, mode=mode, delay=delay, omega=np.array(picks))
            print(f"| {delay:.0f} s | {mode} | " + " | ".join(f"{g:.2e}" for g in at) + " |")
        none = error_gain(follower, mode="none", delay=delay, omega=w)
        for mode in MODES[1:]:
            worse = np.nonzero(error_gain(follower, mode=mode, delay=delay, omega=w) > none)[0]
            where = f"{w[worse[0]]:.2f} rad/s" if len(worse) else "never (up to 10 rad/s)"
            crossings.append(f"data {delay:.0f} s old: {mode} is worse than none from {where}")
        ax.loglog(w, error_gain(follower, mode="none", delay=0.0, omega=w), ":", color="k",
                  label="no delay")
        ax.set_title(f"data {delay:.0f} s old")
        ax.set_xlabel("leader motion frequency (rad/s)")
        ax.grid(alpha=0.3, which="both")
    print("\n" + "\n".join(crossings))
    axes[0].set_ylabel("|formation error| / |leader motion|")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-figures", type=Path, default=REPO / "docs" / "figures")
    args = parser.parse_args()
    args.out_figures.mkdir(parents=True, exist_ok=True)
    kept = results_table()
    figure_separations(kept, args.out_figures / "compensation-separations.png")
    studies()
    frequency(args.out_figures / "compensation-frequency.png")


if __name__ == "__main__":
    main()
