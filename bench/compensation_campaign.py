"""The delay-loss campaign per compensation mode, side by side.

Flies scenarios/campaigns/delay-loss-compensation-{none,velocity,model}.toml (one transport
delay on every link, 0 to 8 s; one loss probability on every link; follower masses within
+-10 %; limit: max_error 5 cm), each into RESULTS/<campaign>/ (a campaign already flown
there is not flown again), then prints, per loss probability, the largest delay with every
run within the limit for each mode, the ratio to none, and the largest max_error per
delay, and draws docs/figures/compensation-delay-limit.png. Usage:

    .venv/bin/python bench/compensation_campaign.py [--workers 2] [--results DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from cosim_formation.control.compensation import MODES
from cosim_formation.sweep import load_campaign, run_campaign

REPO = Path(__file__).resolve().parents[1]
CAMPAIGNS = REPO / "scenarios" / "campaigns"


def fly(mode: str, results: Path, workers: int) -> tuple[dict, list[dict]]:
    path = CAMPAIGNS / f"delay-loss-compensation-{mode}.toml"
    out = results / path.stem
    result = run_campaign(load_campaign(path), out_dir=out, workers=workers, progress=False)
    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    return report, result.records


def worst_by_cell(records: list[dict]) -> dict[tuple[float, float], float]:
    cells: dict[tuple[float, float], float] = {}
    for r in records:
        key = (float(r["parameters"]["loss"]), float(r["parameters"]["delay"]))
        value = r["metrics"].get("max_error")
        value = np.inf if r["status"] != "ok" or value is None else float(value)
        cells[key] = max(cells.get(key, -np.inf), value)
    return cells


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--results", type=Path, default=REPO / "results" / "sweeps")
    parser.add_argument("--figure", type=Path,
                        default=REPO / "docs" / "figures" / "compensation-delay-limit.png")
    args = parser.parse_args()
    tolerated, worst = {}, {}
    for mode in MODES:
        report, records = fly(mode, args.results, args.workers)
        table = report["beyond_limit"]
        tolerated[mode] = {float(k): (None if v is None else float(v))
                           for k, v in table["tolerated"].items()}
        worst[mode] = worst_by_cell(records)
        print(f"{mode}: {report['recorded_runs']} runs, status {report['status']}")
    losses = sorted(tolerated["none"])
    print("\n| loss | " + " | ".join(f"largest delay within 5 cm, {m}" for m in MODES)
          + " | ratio model / none | ratio velocity / none |")
    print("|---|" + "---|" * (len(MODES) + 2))
    for loss in losses:
        row = [tolerated[m][loss] for m in MODES]
        none = row[0]

        def ratio(value, none=none):
            return "-" if not none or value is None else f"{value / none:.1f}"

        cells = ["-" if v is None else f"{v:g} s" for v in row]
        print(f"| {loss:g} | " + " | ".join(cells) + f" | {ratio(row[2])} | {ratio(row[1])} |")
    delays = sorted({d for (_, d) in worst["none"]})
    print("\nLargest max_error over the runs (cm) per delay (columns) and loss:\n")
    print("| mode | loss | " + " | ".join(f"{d:g} s" for d in delays) + " |")
    print("|---|---|" + "---|" * len(delays))
    for mode in MODES:
        for loss in losses:
            cells = [100 * worst[mode][(loss, d)] for d in delays]
            print(f"| {mode} | {loss:g} | " + " | ".join(f"{c:.2f}" for c in cells) + " |")
    figure(worst, losses, delays, args.figure)


def figure(worst: dict, losses: list[float], delays: list[float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(losses), figsize=(4.2 * len(losses), 3.8), sharey=True)
    colours = {"none": "0.4", "velocity": "tab:orange", "model": "tab:blue"}
    for ax, loss in zip(np.atleast_1d(axes), losses, strict=True):
        for mode in MODES:
            values = [100 * worst[mode][(loss, d)] for d in delays]
            ax.semilogy(delays, values, "o-", color=colours[mode], label=mode)
        ax.axhline(5.0, color="tab:red", ls=":", lw=1, label="limit 5 cm")
        ax.set_title(f"loss {loss:g} on every link")
        ax.set_xlabel("delay on every link (s)")
        ax.grid(alpha=0.3, which="both")
    np.atleast_1d(axes)[0].set_ylabel("largest max_error over the runs (cm)")
    np.atleast_1d(axes)[0].legend(fontsize=8)
    fig.suptitle("Delay-loss campaign per compensation mode")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
