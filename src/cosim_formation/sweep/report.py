"""The campaign's report: percentiles, rates, the limit boundary, figures.

Written into the output folder:

- ``report.json`` and ``report.md``: the number of runs by status, the failure rate (runs
  whose status is not ``ok``), the percentiles (5, 25, 50, 75, 95, max) of the metrics
  over the runs that finished, and -- with a ``limit`` -- the share of runs beyond it
  (metric above the limit, or failed) by value of the report's ``x`` and ``y``
  parameters, and for each value of ``y`` the largest value of ``x`` up to which every
  run stayed within the limit;
- ``error_vs_parameters.png``: the metric against ``x`` and against ``y`` (one dot per
  run, coloured by the other parameter; failed runs as crosses on the top edge);
- ``error_hist.png``: the histogram of the metric, with the limit;
- ``beyond_limit.png``: the share of runs beyond the limit (or failed) over ``x`` and
  ``y`` (a map with one cell per pair; a curve when there is only ``x``);
- ``report.html``: the same tables (with units) and the figures in one self-contained page.

A numeric parameter with at most 12 distinct values is shown by value; one with more is
cut into 8 bins of equal width.
"""

from __future__ import annotations

import itertools
import json
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cosim_formation.report import style
from cosim_formation.sweep.campaign import LoadedCampaign
from cosim_formation.sweep.schema import FOLLOWER_METRICS, METRICS
from cosim_formation.sweep.store import write_atomic

PERCENTILES = (5, 25, 50, 75, 95, 100)
#: the key of each percentile in report.json (the 100th is the maximum)
PERCENTILE_KEYS = tuple("max" if p == 100 else f"p{p}" for p in PERCENTILES)
MAX_CATEGORIES = 12
BINS = 8
FIGURES = ("error_vs_parameters.png", "error_hist.png", "beyond_limit.png")


@dataclass(frozen=True)
class Axis:
    """A parameter as the report shows it: each run's category and the category labels.

    Attributes
    ----------
    name : str
        Parameter column.
    labels : list of str
        Category labels in order.
    index : ndarray of int, shape (n_runs,)
        Each run's category.
    values : ndarray of float, shape (n_runs,)
        Each run's value (NaN for a value that is not a number).
    centers : list of float or None
        Numeric position of each category (None for categories that are not numbers).
    unit : str
        The parameter's unit (``"-"``: none).

    """

    name: str
    labels: list[str]
    index: np.ndarray
    values: np.ndarray
    centers: list[float] | None
    unit: str = "-"

    @property
    def label(self) -> str:
        """``name [unit]``, for an axis or a table heading."""
        return f"{self.name} [{self.unit}]" if self.name else ""


def make_axis(name: str, raw: list[Any], unit: str = "-") -> Axis:
    """Categories of a parameter over the runs (by value, or in equal-width bins)."""
    values = np.array([math.nan if isinstance(v, bool) or not isinstance(v, int | float)
                       else float(v) for v in raw])
    if len(raw) and not np.isnan(values).any():
        distinct = sorted(set(values.tolist()))
        if len(distinct) <= MAX_CATEGORIES:
            index = np.array([distinct.index(v) for v in values.tolist()], dtype=int)
            return Axis(name, [f"{v:g}" for v in distinct], index, values, distinct, unit)
        edges = np.linspace(values.min(), values.max(), BINS + 1)
        index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
        labels = [f"{a:.3g}-{b:.3g}" for a, b in itertools.pairwise(edges)]
        centers = [float((a + b) / 2) for a, b in itertools.pairwise(edges)]
        return Axis(name, labels, index, values, centers, unit)
    texts = [json.dumps(v) if not isinstance(v, str) else v for v in raw]
    distinct_texts = list(dict.fromkeys(texts))
    index = np.array([distinct_texts.index(t) for t in texts], dtype=int)
    return Axis(name, distinct_texts, index, values, None, unit)


def percentiles(records: list[dict[str, Any]]) -> dict[str, dict[str, float | None]]:
    """Percentiles of each metric over the runs that finished (status ``ok``)."""
    ok = [r for r in records if r["status"] == "ok"]
    names = [m for m in METRICS if m != "time_reached"]
    for record in records:
        names += [k for k in record["metrics"]
                  if k.rpartition(".")[2] in FOLLOWER_METRICS[:3] and k not in names]
    out = {}
    for name in names:
        values = np.array([r["metrics"].get(name) for r in ok
                           if r["metrics"].get(name) is not None], dtype=float)
        stats: dict[str, float | None] = {"n": float(len(values))}
        for p, key in zip(PERCENTILES, PERCENTILE_KEYS, strict=True):
            stats[key] = float(np.percentile(values, p)) if len(values) else None
        stats["mean"] = float(values.mean()) if len(values) else None
        out[name] = stats
    return out


def _metric(records: list[dict[str, Any]], name: str) -> np.ndarray:
    return np.array([math.nan if r["metrics"].get(name) is None else r["metrics"][name]
                     for r in records], dtype=float)


def _beyond(records: list[dict[str, Any]], metric: str, limit: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """Whether each run failed, and whether it is beyond the limit (above it, or failed)."""
    failed = np.array([r["status"] != "ok" for r in records])
    return failed, failed | ~(_metric(records, metric) <= limit)


def _axes(records: list[dict[str, Any]], loaded: LoadedCampaign) -> list[Axis]:
    campaign = loaded.campaign
    # the report's x and y, else the first parameters (each column is one parameter's)
    chosen = [n for n in (campaign.report.x, campaign.report.y) if n is not None]
    names = [*chosen, *(c for c in campaign.columns if c not in chosen)][:2]
    units = campaign.units
    return [make_axis(n, [r["parameters"].get(n) for r in records], units.get(n, "-"))
            for n in names]


def beyond_table(records: list[dict[str, Any]], axes: list[Axis], *, metric: str,
                 limit: float) -> dict[str, Any]:
    """Share of runs beyond the limit (metric above it, or failed) per (x, y) cell.

    Returns
    -------
    dict
        ``x``, ``y`` (labels), ``runs``, ``beyond``, ``failed`` (counts, shape
        (len(y), len(x)), as lists), ``tolerated`` (y label -> the largest x label up to
        which every run is within the limit, or None).

    """
    failed, over = _beyond(records, metric, limit)
    x = axes[0]
    y = axes[1] if len(axes) > 1 else Axis("", [""], np.zeros(len(records), int),
                                           np.zeros(len(records)), None)
    shape = (len(y.labels), len(x.labels))
    runs, beyond, fails = (np.zeros(shape, int) for _ in range(3))
    np.add.at(runs, (y.index, x.index), 1)
    np.add.at(beyond, (y.index, x.index), over.astype(int))
    np.add.at(fails, (y.index, x.index), failed.astype(int))
    tolerated: dict[str, str | None] = {}
    for row, label in enumerate(y.labels):
        best = None
        for col, x_label in enumerate(x.labels):
            if runs[row, col] and beyond[row, col]:
                break
            if runs[row, col]:
                best = x_label
        tolerated[label] = best
    return {"x": x.labels, "y": y.labels, "x_name": x.label, "y_name": y.label,
            "runs": runs.tolist(), "beyond": beyond.tolist(), "failed": fails.tolist(),
            "tolerated": tolerated}


def summarize_campaign(records: list[dict[str, Any]], loaded: LoadedCampaign
                       ) -> dict[str, Any]:
    """The content of report.json."""
    campaign = loaded.campaign
    statuses = dict(Counter(r["status"] for r in records))
    n = len(records)
    out: dict[str, Any] = {
        "campaign": str(loaded.path), "title": campaign.title, "total_runs":
        campaign.total_runs, "recorded_runs": n, "status": statuses,
        "failure_rate": (n - statuses.get("ok", 0)) / n if n else None,
        "metric": campaign.report.metric, "limit": campaign.report.limit,
        "percentiles": percentiles(records),
        "errors": sorted({r["error"].splitlines()[0] for r in records if r["error"]})[:20],
        "units": {**campaign.units, campaign.report.metric: metric_unit(campaign.report.metric)},
    }
    axes = _axes(records, loaded)
    if campaign.report.limit is not None and n:
        _, over = _beyond(records, campaign.report.metric, campaign.report.limit)
        out["beyond_limit_rate"] = float(over.mean())
        if axes:
            out["beyond_limit"] = beyond_table(records, axes, metric=campaign.report.metric,
                                               limit=campaign.report.limit)
    return out


def _save(fig: Figure, path: Path, title: str) -> Path:
    fig.suptitle(title, fontsize=11)
    return style.save(fig, path)


def figure_error_vs(records: list[dict[str, Any]], axes: list[Axis], path: Path, *,
                    metric: str, limit: float | None, title: str) -> Path:
    """The metric against each plotted parameter, one dot per run."""
    values = _metric(records, metric)
    failed = np.array([r["status"] != "ok" for r in records])
    fig = Figure(figsize=(5.2 * max(1, len(axes)), 4.2), layout="constrained")
    finite = values[np.isfinite(values) & ~failed]
    top = max(float(finite.max()) if finite.size else 1.0, limit or 0.0) * 1.08
    for k, axis in enumerate(axes):
        ax = fig.add_subplot(1, max(1, len(axes)), k + 1)
        other = axes[1 - k] if len(axes) > 1 else None
        by_value = axis.centers is not None and axis.centers == sorted(set(axis.values.tolist()))
        x = axis.values if by_value else axis.index.astype(float)
        rng = np.random.default_rng(0)
        spread = 0.0 if axis.centers is None or len(axis.labels) < 2 else \
            0.012 * (max(axis.centers) - min(axis.centers))
        jitter = rng.uniform(-spread, spread, len(x))
        colour = other.index if other is not None else np.zeros(len(x))
        ok = ~failed
        points = ax.scatter(x[ok] + jitter[ok], values[ok], c=colour[ok], s=14,
                            cmap="viridis", vmin=0, vmax=max(1, np.max(colour)))
        if failed.any():
            ax.scatter(x[failed] + jitter[failed], np.full(failed.sum(), top), marker="x",
                       color="tab:red", s=30, label="failed run")
        if limit is not None:
            ax.axhline(limit, color="tab:red", ls="--", lw=1,
                       label=f"limit {limit:g} {metric_unit(metric)}")
        if axis.centers is None or not np.array_equal(x, axis.values):
            ax.set_xticks(range(len(axis.labels)), axis.labels, rotation=30)
        ax.set_xlabel(axis.label)
        ax.set_ylabel(f"{metric} [{metric_unit(metric)}]")
        ax.set_ylim(bottom=0.0, top=top * 1.04)
        ax.grid(alpha=0.3)
        if failed.any() or limit is not None:  # a legend only for what has a label
            ax.legend(loc="upper left", fontsize=8)
        if other is not None:
            bar = fig.colorbar(points, ax=ax, ticks=range(len(other.labels)))
            bar.ax.set_yticklabels(other.labels)
            bar.set_label(other.label)
    return _save(fig, path, title)


def figure_hist(records: list[dict[str, Any]], path: Path, *, metric: str,
                limit: float | None, title: str) -> Path:
    """Histogram of the metric over the finished runs."""
    values = _metric([r for r in records if r["status"] == "ok"], metric)
    values = values[np.isfinite(values)]
    n_failed = sum(r["status"] != "ok" for r in records)
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    if values.size:
        ax.hist(values, bins=min(40, max(5, values.size // 4)), color="tab:blue", alpha=0.8)
    if limit is not None:
        ax.axvline(limit, color="tab:red", ls="--", lw=1,
                   label=f"limit {limit:g} {metric_unit(metric)}")
        ax.legend()
    ax.set_xlabel(f"{metric} [{metric_unit(metric)}]")
    ax.set_ylabel("runs")
    ax.grid(alpha=0.3)
    ax.set_title(f"{values.size} finished runs, {n_failed} failed "
                 f"({n_failed / max(1, len(records)):.1%})", fontsize=10)
    return _save(fig, path, title)


def figure_beyond(table: dict[str, Any], path: Path, *, metric: str, limit: float,
                  title: str) -> Path:
    """Share of runs beyond the limit or failed, per (x, y) cell."""
    runs = np.array(table["runs"], dtype=float)
    share = np.where(runs > 0, np.array(table["beyond"]) / np.maximum(runs, 1), np.nan)
    failed = np.array(table["failed"])
    fig = Figure(figsize=(max(6.0, 0.75 * len(table["x"]) + 2.5),
                          max(3.6, 0.5 * len(table["y"]) + 2.2)), layout="constrained")
    ax = fig.add_subplot()
    if len(table["y"]) > 1 or table["y_name"]:
        image = ax.imshow(share, origin="lower", aspect="auto", cmap="RdYlGn_r", vmin=0,
                          vmax=1)
        for (row, col), value in np.ndenumerate(share):
            if np.isfinite(value):
                text = f"{value:.0%}" + (f"\n{failed[row, col]} failed"
                                         if failed[row, col] else "")
                ax.text(col, row, text, ha="center", va="center", fontsize=7,
                        color="black")
        ax.set_yticks(range(len(table["y"])), table["y"])
        ax.set_ylabel(table["y_name"])
        bar = fig.colorbar(image, ax=ax)
        bar.set_label(f"share of runs with {metric} > {limit:g} or failed")
    else:
        ax.plot(range(len(table["x"])), share[0], "o-", label=f"{metric} > {limit:g} or "
                "failed")
        ax.plot(range(len(table["x"])), failed[0] / np.maximum(runs[0], 1), "x--",
                color="tab:red", label="failed")
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel("share of runs")
        ax.legend()
        ax.grid(alpha=0.3)
    ax.set_xticks(range(len(table["x"])), table["x"], rotation=30)
    ax.set_xlabel(table["x_name"])
    return _save(fig, path, title)


def _markdown(summary: dict[str, Any]) -> str:
    lines = [f"# {summary['title'] or summary['campaign']}", "",
             f"Campaign `{summary['campaign']}`: {summary['recorded_runs']} of "
             f"{summary['total_runs']} runs recorded; status "
             + ", ".join(f"{k} {v}" for k, v in sorted(summary["status"].items()))
             + (f"; failure rate {summary['failure_rate']:.1%}."
                if summary["failure_rate"] is not None else "."), "",
             "| metric | n | p5 | p25 | p50 | p75 | p95 | max |", "|---|" + "---|" * 7]
    for name, stats in summary["percentiles"].items():
        cells = ["" if stats[k] is None else f"{stats[k]:.4g}" for k in PERCENTILE_KEYS]
        lines.append(f"| {name} | {int(stats['n'])} | " + " | ".join(cells) + " |")
    table = summary.get("beyond_limit")
    if table:
        lines += ["", f"Share of runs with {summary['metric']} > {summary['limit']:g} "
                  f"or failed ({summary['beyond_limit_rate']:.1%} overall), rows "
                  f"{table['y_name'] or '-'}, columns {table['x_name']}:", "",
                  "| | " + " | ".join(table["x"]) + " |", "|---|" + "---|" * len(table["x"])]
        lines += ["| " + " | ".join(row) + " |" for row in _beyond_rows(table)]
        lines += ["", f"Largest {table['x_name']} with every run within the limit:", ""]
        lines += [f"- {table['y_name']} = {y}: {x if x is not None else 'none'}"
                  if table["y_name"] else f"- {x if x is not None else 'none'}"
                  for y, x in table["tolerated"].items()]
    if summary["errors"]:
        lines += ["", "Errors (first line of each kind):", ""]
        lines += [f"- {e}" for e in summary["errors"]]
    return "\n".join(lines) + "\n"


def _beyond_rows(table: dict[str, Any]) -> list[list[str]]:
    """Each row of the beyond-limit table: its y label, then ``beyond/runs`` per x cell."""
    return [[label, *(f"{b}/{n}" if n else "" for b, n in
                      zip(table["beyond"][row], table["runs"][row], strict=True))]
            for row, label in enumerate(table["y"])]


#: unit of each campaign metric (by the last part of its name for the follower metrics)
METRIC_UNITS = {"max_error": "m", "rms_error": "m", "final_error": "m", "min_distance": "m",
                "lost_fraction": "-", "time_reached": "s", "wall_time": "s",
                "max_after_settle": "m", "rms_after_settle": "m", "final_error_norm": "m",
                "age_states_max": "s", "age_outputs_max": "s"}


def metric_unit(name: str) -> str:
    """The unit of a metric (``"-"`` when it has none)."""
    return METRIC_UNITS.get(name, METRIC_UNITS.get(name.rpartition(".")[2], "-"))


def _html(summary: dict[str, Any], figures: list[Path]) -> str:
    """The campaign's report.html: what report.md says, as tables, and the figures."""
    from cosim_formation.report import html  # matplotlib-free, but only needed here

    status = html.table(("status", "runs"), sorted(summary["status"].items()))
    intro = (f"<p>Campaign file: <code>{html.esc(summary['campaign'])}</code>; "
             f"{summary['recorded_runs']} of {summary['total_runs']} runs recorded; failure "
             f"rate {html.number(summary['failure_rate'])} (runs whose status is not ok).</p>")
    rows = [(name, metric_unit(name), int(st["n"]),
             *(st[k] for k in (*PERCENTILE_KEYS, "mean")))
            for name, st in summary["percentiles"].items()]
    sections = [("Runs", status),
                ("Metrics over the runs that finished",
                 html.table(("metric", "unit", "n", *PERCENTILE_KEYS, "mean"), rows, left=2))]
    table = summary.get("beyond_limit")
    if table:
        text = (f"<p>Runs with {html.esc(summary['metric'])} &gt; {summary['limit']:g} "
                f"{metric_unit(summary['metric'])} or failed: "
                f"{html.number(summary['beyond_limit_rate'])} of all; by "
                f"{html.esc(table['y_name'] or '-')} (rows) and {html.esc(table['x_name'])} "
                "(columns), beyond / runs:</p>")
        tolerated = [(y, x if x is not None else "none") for y, x in table["tolerated"].items()]
        sections.append(("Beyond the limit", text + html.table(
            (table["y_name"] or "", *table["x"]), _beyond_rows(table), left=len(table["x"]) + 1)
            + f"<p>Largest {html.esc(table['x_name'])} with every run within the limit:</p>"
            + html.table((table["y_name"] or "", table["x_name"]), tolerated, left=2)))
    if summary["errors"]:
        sections.append(("Errors (first line of each kind)",
                         "<ul>" + "".join(f"<li>{html.esc(e)}</li>" for e in summary["errors"])
                         + "</ul>"))
    if figures:
        sections.append(("Figures", "".join(html.figure(p) for p in figures)))
    return html.page(summary["title"] or summary["campaign"], sections, intro=intro)


def write_report(out_dir: Path, records: list[dict[str, Any]], loaded: LoadedCampaign
                 ) -> list[Path]:
    """Write report.json, report.md and the figures; returns their paths."""
    campaign = loaded.campaign
    summary = summarize_campaign(records, loaded)
    out = Path(out_dir)
    files = [write_atomic(out / "report.json", json.dumps(summary, indent=2) + "\n"),
             write_atomic(out / "report.md", _markdown(summary))]
    if not records:
        return [*files, write_atomic(out / "report.html", _html(summary, []))]
    title = campaign.title or loaded.path.stem
    metric, limit = campaign.report.metric, campaign.report.limit
    axes = _axes(records, loaded)
    if axes:
        files.append(figure_error_vs(records, axes, out / FIGURES[0], metric=metric,
                                     limit=limit, title=title))
    files.append(figure_hist(records, out / FIGURES[1], metric=metric, limit=limit,
                             title=title))
    if "beyond_limit" in summary and limit is not None:
        files.append(figure_beyond(summary["beyond_limit"], out / FIGURES[2], metric=metric,
                                   limit=limit, title=title))
    files.append(write_atomic(out / "report.html",
                              _html(summary, [p for p in files if p.suffix == ".png"])))
    return files
