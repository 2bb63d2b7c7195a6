"""What every figure of a flight shares: colours, sizes, legends, event marks.

- **Colours.** The leader is black; the followers take evenly spaced colours of a colormap
  (``tab10`` up to ten followers, ``turbo`` beyond), so no two vehicles share a colour.
- **Legends** sit outside the axes, right of them, in the figure's constrained layout: they
  never squeeze the axes, whatever the number of entries (at most :data:`MANY` vehicles
  get an entry each; a larger formation is drawn as a summary, with a colorbar).
- **Events** are vertical lines (instants) or shaded spans (windows) with one legend entry
  per kind; every artist of an event has the gid ``event:<kind>`` and every line of a
  vehicle ``vehicle:<name>``, so tests can find them.
"""

from __future__ import annotations

import os
import textwrap
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, cast

import matplotlib as mpl
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap, Normalize, to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.axes3d import Axes3D

from cosim_formation.atomic import atomic_path
from cosim_formation.report.events import KINDS, Event

#: resolution of the PNGs, dots per inch
DPI = 110
#: formations of more vehicles than this are drawn as summaries (bands, heat maps)
MANY = 12
LEADER_COLOR = "#000000"
#: colour and style of each event kind
EVENT_STYLE: dict[str, dict[str, Any]] = {
    # colours outside tab10 and broken line styles, so that no event looks like a vehicle
    "geometry switch": {"color": "#636363", "ls": "--"},
    "link down": {"color": "#d62728", "ls": (0, (1, 1))},
    "relay takes over": {"color": "#006d2c", "ls": ":"},
    "input disturbance": {"color": "#a6611a", "ls": "-."},
    "output disturbance": {"color": "#5e3c99", "ls": (0, (3, 1, 1, 1, 1, 1))},
}
SPAN_ALPHA = 0.12
#: colours of the pair distances (not vehicle colours: a pair is not a vehicle)
PAIR_COLORS = ("#8c564b", "#e377c2", "#bcbd22", "#17becf", "#393b79", "#637939",
               "#8c6d31", "#843c39", "#7b4173", "#3182bd")


def follower_colors(n: int) -> list[str]:
    """``n`` distinct colours for the followers (hex strings), none of them black."""
    if n <= 10:
        return [to_hex(c) for c in _table("tab10")[:n]]
    # interpolated between the 256 entries of the table, so that n > 256 stay distinct
    table = _table("turbo")
    grid = np.linspace(0.0, 1.0, len(table))
    at = np.linspace(0.05, 0.95, n)
    rgb = np.column_stack([np.interp(at, grid, table[:, c]) for c in range(3)])
    return [to_hex(c) for c in rgb]


def _table(name: str) -> np.ndarray:
    """The colours of a listed colormap, shape (n, 3 or 4)."""
    return np.asarray(cast(ListedColormap, mpl.colormaps[name]).colors)


def vehicle_colors(vehicles: Sequence[str], leader: str) -> dict[str, str]:
    """Vehicle name -> colour: the leader black, the followers :func:`follower_colors`."""
    followers = [v for v in vehicles if v != leader]
    colors = dict(zip(followers, follower_colors(len(followers)), strict=True))
    colors[leader] = LEADER_COLOR
    return {v: colors[v] for v in vehicles}


def follower_colormap(n: int) -> tuple[ListedColormap, Normalize]:
    """The colours of :func:`follower_colors` as a colormap over follower numbers 1..n."""
    return ListedColormap(follower_colors(n)), Normalize(vmin=0.5, vmax=n + 0.5)


def new_figure(width: float, height: float) -> Figure:
    """A figure in constrained layout, ``width`` x ``height`` inches."""
    return Figure(figsize=(width, height), layout="constrained", dpi=DPI)


def save(fig: Figure, path: str | os.PathLike[str], *, dpi: float = DPI) -> Path:
    """Write a figure as PNG at ``dpi``, whole or not at all (:mod:`cosim_formation.atomic`)."""
    with atomic_path(path) as temporary:
        fig.savefig(temporary, dpi=dpi, format="png")
    return Path(path)


def title(fig: Figure, text: str, shows: str, note: str = "") -> None:
    """Title, the line saying what is shown, and an optional note (e.g. incomplete)."""
    lines = [text, shows] + ([note] if note else [])
    # narrower than the axes, so that the legend right of them never meets the title
    width = max(60, int(fig.get_figwidth() * 8.5))
    fig.suptitle("\n".join(textwrap.fill(line, width) for line in lines), fontsize=10)


def mark_events(ax: Axes, events: Iterable[Event]) -> set[str]:
    """Draw events on a time axis; returns the kinds drawn."""
    kinds = set()
    for e in events:
        style = EVENT_STYLE[e.kind]
        artist: Artist
        if e.end is None:
            artist = ax.axvline(e.start, lw=1.2, color=style["color"], ls=style.get("ls", "-"),
                                zorder=0.5)
        else:
            artist = ax.axvspan(e.start, e.end, color=style["color"], alpha=SPAN_ALPHA, lw=0,
                                zorder=0.4)
        artist.set_gid(f"event:{e.kind}")
        kinds.add(e.kind)
    return kinds


def event_handles(kinds: Iterable[str], events: Sequence[Event]) -> list[Any]:
    """Legend entries of the event kinds drawn (a line for instants, a patch for spans)."""
    present, spans = set(kinds), {e.kind for e in events if e.end is not None}
    return [Patch(color=EVENT_STYLE[kind]["color"], alpha=0.3, label=kind) if kind in spans
            else Line2D([], [], color=EVENT_STYLE[kind]["color"],
                        ls=EVENT_STYLE[kind].get("ls", "-"), label=kind)
            for kind in KINDS if kind in present]


def outside_legend(fig: Figure, handles: Sequence[Any]) -> None:
    """One legend for the figure, right of the axes (constrained layout makes room)."""
    if not handles:
        return
    ncol = 1 if len(handles) <= 24 else 2
    fig.legend(handles=list(handles), loc="outside right upper", fontsize=8, ncol=ncol,
               frameon=False)


def vehicle_handles(colors: dict[str, str], leader: str) -> list[Line2D]:
    """Legend entries of the vehicles (leader first)."""
    order = [leader] + [v for v in colors if v != leader]
    return [Line2D([], [], color=colors[v], lw=2.0 if v == leader else 1.2, label=v)
            for v in order]


def bands(ax: Axes, t: np.ndarray, values: np.ndarray, *, color: str, label: str
          ) -> list[Any]:
    """Percentile bands over vehicles: min-max, 5-95 %, 25-75 %, and the median.

    Parameters
    ----------
    ax : Axes
        Where to draw.
    t : ndarray, shape (n,)
        Time, s.
    values : ndarray, shape (m, n)
        One row per vehicle.
    color : str
        Colour of the bands.
    label : str
        What the rows are (the legend says "<label>: median" etc.).

    Returns
    -------
    list
        Legend handles.

    """
    with np.errstate(all="ignore"):
        lo, p5, p25, p50, p75, p95, hi = np.nanpercentile(values, (0, 5, 25, 50, 75, 95, 100),
                                                          axis=0)
    ax.fill_between(t, lo, hi, color=color, alpha=0.12, lw=0)
    ax.fill_between(t, p5, p95, color=color, alpha=0.22, lw=0)
    ax.fill_between(t, p25, p75, color=color, alpha=0.4, lw=0)
    ax.plot(t, p50, color=color, lw=1.0)
    return [Patch(color=color, alpha=0.12, label=f"{label}: min-max"),
            Patch(color=color, alpha=0.22, label=f"{label}: 5-95 %"),
            Patch(color=color, alpha=0.4, label=f"{label}: 25-75 %"),
            Line2D([], [], color=color, lw=1.0, label=f"{label}: median")]


def bin_max(values: np.ndarray, columns: int = 800) -> np.ndarray:
    """Largest value of each of at most ``columns`` consecutive bins along the last axis.

    A heat map of many samples keeps its peaks this way. ``values`` shape (m, n); returns
    shape (m, min(n, columns)).
    """
    n = values.shape[1]
    if n <= columns:
        return values
    edges = np.linspace(0, n, columns + 1).astype(int)
    with np.errstate(all="ignore"):
        return np.maximum.reduceat(values, edges[:-1], axis=1)


#: in 3-D, z is stretched when its extent is less than this share of the horizontal one
FLAT = 0.3


def to_scale(ax: Axes3D, points: np.ndarray) -> float:
    """Equal scales on x, y, z; a flight flatter than :data:`FLAT` gets z stretched.

    Returns the factor z is drawn with (1.0: to scale).
    """
    if not len(points) or not np.isfinite(points).all():
        return 1.0
    extent = np.maximum(np.ptp(points, axis=0), 1e-6)
    horizontal = max(extent[0], extent[1])
    if extent[2] >= FLAT * horizontal:
        ax.set_aspect("equal")
        return 1.0
    ax.set_box_aspect((extent[0], extent[1], FLAT * horizontal))
    ax.zaxis.set_major_locator(MaxNLocator(4))
    return float(FLAT * horizontal / extent[2])
