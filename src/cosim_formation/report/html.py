"""``report.html``: one self-contained page per results folder (run or campaign).

The page carries everything it shows: figures and the animation embedded as base64 data
URIs, the style inline, no script, no font, nothing fetched from a network. A run's page
has the scenario (title, description, the file itself), the summary as tables with units,
the link counters with what they count, and the figures; a campaign's page has its tables
and figures (:mod:`cosim_formation.sweep.report` builds it with :func:`page`).
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

REPORT = "report.html"

STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:2em auto;
max-width:1250px;padding:0 1em;color:#222;background:#fff}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.6em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#f2f2f2}td.l,th.l{text-align:left}
pre{background:#f7f7f7;padding:.8em;overflow:auto;font-size:.8em;max-height:30em}
figure{margin:1em 0}figure img{max-width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:.9em;color:#555}.note{color:#a40000}
dl{font-size:.9em}dt{font-weight:600}dd{margin:0 0 .4em 1.5em}
"""

#: what the counters of each link count (shown under the link table)
COUNTERS_EXPLAINED = (
    ("sent", "transmissions of the link's sender: one per send instant (the link's rate), "
             "whatever then happens to them"),
    ("delivered", "packets that reached the receiver while the link was up (newer than "
                  "what it held or not)"),
    ("lost", "transmissions lost at random (the link's loss probability)"),
    ("down", "transmissions dropped because the link was down when they were sent, and "
             "packets whose arrival fell in a down window"),
    ("relayed", "samples of another origin (not the sender's own data) that this link "
                "brought and that became the receiver's newest"),
    ("sent ≠ delivered + lost + down", "packets still in flight when the run ended (sent "
     "in its last delay steps) are counted as sent only"),
    ("relayed steps", "per receiver and origin: steps at which the sample it held had "
     "come through a relay; it differs from the sum of relayed arrivals by the arrivals "
     "of the run's last step (counted, never held during a counted step) and by relayed "
     "samples held for several steps"),
    ("delay steps", "the delay of each stream in whole steps: max(1, ceil(delay / step))"),
)


def esc(value: Any) -> str:
    """HTML-escaped text of a value."""
    return html.escape(str(value), quote=True)


def number(value: Any, digits: int = 4) -> str:
    """A number for a table (``–`` for None or not finite)."""
    if value is None or isinstance(value, bool):
        return "–" if value is None else ("yes" if value else "no")
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}" if math.isfinite(value) else "–"
    return esc(value)


def table(headers: Sequence[str], rows: Iterable[Sequence[Any]], *, left: int = 1) -> str:
    """An HTML table; the first ``left`` columns are text, the others numbers."""
    head = "".join(f'<th class="l">{esc(h)}</th>' if i < left else f"<th>{esc(h)}</th>"
                   for i, h in enumerate(headers))
    body = []
    for row in rows:
        cells = "".join(f'<td class="l">{esc(c)}</td>' if i < left else f"<td>{number(c)}</td>"
                        for i, c in enumerate(row))
        body.append(f"<tr>{cells}</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def figure(path: Path, caption: str = "") -> str:
    """An embedded image (PNG, GIF: a ``data:`` URI) with its caption (default: its name)."""
    kind = {".png": "image/png", ".gif": "image/gif"}[path.suffix.lower()]
    uri = f"data:{kind};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"
    return (f'<figure><img src="{uri}" alt="{esc(path.name)}">'
            f"<figcaption>{esc(caption or path.name)}</figcaption></figure>")


def page(title: str, sections: Sequence[tuple[str, str]], *, intro: str = "") -> str:
    """A whole page: ``sections`` are (heading, HTML body) pairs."""
    parts = [f"<h2>{esc(h)}</h2>\n{body}" for h, body in sections]
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{esc(title)}</title><style>{STYLE}</style></head><body>"
            f"<h1>{esc(title)}</h1>{intro}\n" + "\n".join(parts) + "</body></html>\n")


# --- a run ---------------------------------------------------------------------------
def _run_table(summary: dict[str, Any]) -> str:
    rows = [
        ("complete", summary["complete"], ""),
        ("time reached", summary["time_reached"], "s"),
        ("stop time", summary["stop_time"], "s"),
        ("steps", summary["steps"], ""),
        ("wall time", summary["wall_time"], "s"),
        ("real-time factor (simulated time / wall time)", summary["real_time_factor"], "-"),
        ("settle time (statistics from)", summary["settle_time"], "s"),
    ]
    md = summary.get("min_distance")
    if md:
        rows.append((f"closest approach ({' - '.join(md['pair'])}, t = {md['time']:g} s)",
                     md["distance"], "m"))
    for r in summary.get("relay_takeover") or []:
        start, end = r["down"]
        rows.append((f"relay takes over for {r['follower']} (leader link down {start:g} to "
                     f"{end:g} s)", "none" if r["time"] is None else r["time"], "s"))
    out = table(("quantity", "value", "unit"), rows, left=1)
    if summary.get("error"):
        out += f'<p class="note">stopped: {esc(summary["error"])}</p>'
    return out


def _follower_table(summary: dict[str, Any]) -> str:
    headers = ("follower", "delay compensation", "RMS |e| after settle [m]",
               "max |e| after settle [m]", "final |e| [m]", "final e_x [m]", "final e_y [m]",
               "final e_z [m]",
               "age of leader outputs: mean [s]", "max [s]",
               "age of leader states: mean [s]", "max [s]")
    rows = [(name, m.get("compensation", "none"), m["rms_after_settle"], m["max_after_settle"],
             m["final_error_norm"], *m["final_error"], m["age_outputs"]["mean"],
             m["age_outputs"]["max"], m["age_states"]["mean"], m["age_states"]["max"])
            for name, m in summary["followers"].items()]
    return ("<p>Formation error e = p_F - p_L - d of the measured positions, with the "
            "desired separation d in force.</p>" + table(headers, rows, left=2))


def _link_tables(links: dict[str, Any] | None) -> str:
    if not links:
        return "<p>No links: the followers get no leader data.</p>"
    rows = [(label, stream, c["sent"], c["delivered"], c["lost"], c["down"], c["relayed"],
             c["sent"] - c["delivered"] - c["lost"] - c["down"],
             links.get("delay_steps", {}).get(label, {}).get(stream))
            for label, streams in links["links"].items() for stream, c in streams.items()]
    out = table(("link", "stream", "sent", "delivered", "lost", "down", "relayed",
                 "in flight at the end", "delay steps"), rows, left=2)
    received = [(tap, stream, v["relayed_steps"]) for tap, streams in
                links.get("receivers", {}).items() for stream, v in streams.items()]
    if received:
        out += table(("receiver <- origin", "stream", "relayed steps"), received, left=2)
    return (out + "<p>What the counters count (numbers of packets, or of steps):</p><dl>"
            + "".join(f"<dt>{esc(k)}</dt><dd>{esc(v)}</dd>" for k, v in COUNTERS_EXPLAINED)
            + "</dl>")


def _provenance(summary: dict[str, Any]) -> str:
    """What the run was: the command, the options that changed it, the version, the FMUs."""
    prov = summary.get("provenance") or {}
    engine = prov.get("engine") or {}
    rows = [("command", prov.get("command") or "(flown from Python)"),
            ("package version", f"cosim-formation {prov.get('package_version', '?')}"),
            ("scenario file", (prov.get("scenario") or {}).get("path", summary["scenario"])),
            ("step loop", f"{engine.get('ran', '?')} (asked: {engine.get('asked', '?')})"
                          + (f": {engine['reason']}" if engine.get("reason") else ""))]
    overrides = prov.get("overrides") or {}
    rows += [(f"override {option}", ", ".join(map(str, value)) if isinstance(value, list)
              else str(value)) for option, value in overrides.items()]
    if not overrides:
        rows.append(("overrides", "none: the scenario file as it is"))
    out = table(("what", "value"), rows, left=2)
    fmus = [(vehicle, f["name"], f["sha256"], f["path"])
            for vehicle, f in (prov.get("fmus") or {}).items()]
    if fmus:
        out += table(("vehicle", "plant FMU", "SHA-256", "path"), fmus, left=4)
    return out


def write_run_page(folder: Path, summary: dict[str, Any], *, scenario_text: str, title: str,
                   description: str, figures: Sequence[Path], animation: Path | None = None,
                   note: str = "") -> Path:
    """Write the page of one run as ``report.html`` in ``folder``; returns the path.

    Parameters
    ----------
    folder : Path
        The run's results folder.
    summary : dict
        The content of summary.json.
    scenario_text : str
        The scenario as flown (every option applied: the results folder's
        ``scenario.toml``).
    title, description : str
        The scenario's title and description.
    figures : sequence of Path
        PNG files to embed, in order.
    animation : Path, optional
        GIF to embed.
    note : str
        A warning shown at the top (e.g. the run stopped early).

    """
    intro = f"<p>{esc(description)}</p>" if description else ""
    intro += f"<p>Scenario file: <code>{esc(summary['scenario'])}</code></p>"
    if note:
        intro += f'<p class="note">{esc(note)}</p>'
    if summary.get("settle_note"):
        intro += f'<p class="note">{esc(summary["settle_note"])}</p>'
    sections = [("Run", _run_table(summary)), ("What was flown", _provenance(summary)),
                ("Followers", _follower_table(summary)),
                ("Links", _link_tables(summary.get("links")))]
    if animation is not None:
        sections.append(("Animation", figure(animation, "the formation from above and in "
                                                        "3-D; links by state")))
    if figures:
        sections.append(("Figures", "".join(figure(p) for p in figures)))
    sections.append(("Scenario as flown (scenario.toml)", f"<pre>{esc(scenario_text)}</pre>"))
    path = Path(folder) / REPORT
    path.write_text(page(title or "Formation flight", sections, intro=intro), encoding="utf-8")
    return path


# --- a fidelity study ----------------------------------------------------------------
def fidelity_page(summary: dict[str, Any], *, figure_path: Path | None,
                  runs: Sequence[str]) -> str:
    """The page of a fidelity study (its summary.json, its figure, links to the runs).

    Parameters
    ----------
    summary : dict
        The study's summary.json.
    figure_path : Path, optional
        fidelity.png.
    runs : sequence of str
        The plant labels; each run's own page is ``<label>/report.html``.

    """
    rows = [(label, f, m["rms_after_settle"], m["max_after_settle"], m["final_error_norm"],
             p["complete"], p["wall_time"])
            for label, p in summary["plants"].items() for f, m in p["followers"].items()]
    plants = table(("plant", "follower", "RMS |e| after settle [m]",
                    "max |e| after settle [m]", "final |e| [m]", "complete", "wall time [s]"),
                   rows, left=2)
    diffs = [(pair, who, of, peak["max"], peak["time"])
             for pair, d in summary["differences"].items()
             for key, of in (("position", "true position"), ("formation_error", "formation error"))
             for who, peak in d[key].items()]
    differences = table(("runs", "vehicle", "of", "largest difference [m]", "at [s]"),
                        diffs, left=3)
    links = "".join(f'<li><a href="{esc(r)}/{REPORT}">{esc(r)}</a></li>' for r in runs)
    sections = [("Formation error by plant", plants),
                ("Differences between the runs", differences)]
    if figure_path is not None:
        sections.append(("Figure", figure(figure_path)))
    sections.append(("Each run's page", f"<ul>{links}</ul>"))
    intro = (f"<p>Scenario <code>{esc(summary['scenario'])}</code>, design "
             f"{esc(summary['design'])}, statistics from {summary['settle_time']:g} s; "
             f"differences against {esc(summary['reference'])}.</p>")
    return page("Fidelity study", sections, intro=intro)
