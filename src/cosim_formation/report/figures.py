"""Figures of a formation flight, like the paper's Figs. 4-11, for any number of vehicles.

- ``positions.png``: x, y, z of every vehicle over time (measured outputs), with the
  leader's command (Figs. 4, 6, 8);
- ``trajectory3d.png``: the paths in 3-D and from above, to scale, where the vehicles
  really are (plant positions, no output disturbance), start and end marked (Figs. 5, 9);
- ``separations.png``: each follower's position relative to the leader per axis with the
  desired separation (Fig. 7; for more than :data:`FEW` followers the formation error per
  axis instead), and the distances between the vehicles;
- ``formation_error.png``: ``|p_F - p_L - d|`` of every follower over time, and for four
  followers or more a heat map of it (follower against time);
- ``controls.png``: the control inputs u1..u4 the plants get (Fig. 10);
- ``pwm.png``: the motor PWM values of eq. (22) (Fig. 11).

A formation of more than :data:`~cosim_formation.report.style.MANY` vehicles is drawn as a
summary: followers as thin lines coloured by number with a colorbar, or as percentile
bands over the followers; motors as a band per vehicle. Every time axis marks the events
of :mod:`cosim_formation.report.events`. Matplotlib's object interface is used (no pyplot
state), so figures can be made from any thread and nothing is shown on screen.
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d.axes3d import Axes3D

from cosim_formation.report import style
from cosim_formation.report.events import Event
from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import formation_error

FIGURES = ("positions.png", "trajectory3d.png", "separations.png", "formation_error.png",
           "controls.png", "pwm.png")
#: up to this many followers, separations.png shows each one's relative position
FEW = 4
#: up to this many vehicle pairs, each pair's distance is drawn
FEW_PAIRS = 10
MEASURED = "measured outputs (plant position + output disturbance)"
TRUE = "true positions (plant states, without output disturbance)"
INPUTS = "plant inputs (controller output + input disturbance)"


class _Look:
    """What the figures of one record share: colours, events, summary or not."""

    def __init__(self, record: FlightRecord, events: Sequence[Event]) -> None:
        self.record = record
        self.events = list(events)
        self.colors = style.vehicle_colors(record.vehicles, record.leader)
        self.many = len(record.vehicles) > style.MANY
        self.kinds: set[str] = set()

    def mark(self, ax: Axes) -> None:
        self.kinds |= style.mark_events(ax, self.events)

    def line(self, ax: Axes, v: str, x: np.ndarray, y: np.ndarray, **kw: Any) -> None:
        leader = v == self.record.leader
        lw = 1.6 if leader else (0.5 if self.many else 1.0)
        (artist,) = ax.plot(x, y, color=self.colors[v], lw=lw, zorder=3 if leader else 2,
                            **kw)
        artist.set_gid(f"vehicle:{v}")

    def legend(self, fig: Figure, axes: Sequence[Axes], extra: Sequence[Any] = (), *,
               bar: bool = True, leader: bool = True) -> None:
        """Vehicles, ``extra`` entries, then the events.

        A large formation lists only the leader; its followers get a colorbar when ``bar``
        (they are drawn as lines coloured by number) and none when they are drawn as bands.
        """
        rec = self.record
        if self.many:
            handles = style.vehicle_handles({rec.leader: self.colors[rec.leader]}, rec.leader)
            handles = handles if leader else []
            if bar:
                cmap, norm = style.follower_colormap(len(rec.followers))
                colorbar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=list(axes),
                                        location="bottom", shrink=0.5, aspect=50, pad=0.01)
                colorbar.set_label("follower number (order of the scenario)", fontsize=8)
        else:
            handles = style.vehicle_handles(self.colors, rec.leader)[0 if leader else 1:]
        handles += list(extra) + style.event_handles(self.kinds, self.events)
        style.outside_legend(fig, handles)


def _time_figure(record: FlightRecord, events: Sequence[Event], size: tuple[float, float],
                 rows: int) -> tuple[_Look, Figure, list[Axes]]:
    """The record's look, a new figure of ``size`` inches and its ``rows`` time axes."""
    look = _Look(record, events)
    fig = style.new_figure(*size)
    axes = list(np.atleast_1d(fig.subplots(rows, 1, sharex=True)))
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return look, fig, axes


def positions(record: FlightRecord, events: Sequence[Event] = (), *, note: str = ""
              ) -> Figure:
    """Positions on the three axes over time (measured outputs), with the command."""
    look, fig, axes = _time_figure(record, events, (11, 7.5), 3)
    t = record.time
    for ax, axis in zip(axes, "xyz", strict=True):
        look.mark(ax)
        for v in record.vehicles:
            look.line(ax, v, t, record.get(v, axis))
        ax.plot(t, record.get(record.leader, f"r_{axis}"), color="0.35", ls="--", lw=0.9,
                zorder=4)
        ax.set_ylabel(f"{axis} [m]")
    command = Line2D([], [], color="0.35", ls="--", lw=0.9, label="leader's command")
    look.legend(fig, axes, [command])
    style.title(fig, "Positions of the formation", f"shows: {MEASURED}", note)
    return fig


def _scatter(ax: Axes, points: np.ndarray, dims: int, **style_: Any) -> Any:
    """Points of shape (m, 3) (or (3,)), in 3-D (``dims`` 3) or from above (2)."""
    p = np.atleast_2d(points)
    if dims == 3:
        return ax.scatter(p[:, 0], p[:, 1], zs=p[:, 2], **style_)
    return ax.scatter(p[:, 0], p[:, 1], **style_)


def _mark_paths(look: _Look, ax: Axes, paths: dict[str, np.ndarray], t: np.ndarray,
                dims: int) -> None:
    """A diamond on each concerned vehicle's path where each event starts."""
    for e in look.events:
        k = int(np.searchsorted(t, e.start - 1e-9))
        if k >= len(t):
            continue
        # an event of the whole formation: on every path, or only the leader's when many
        vehicles = e.vehicles or ((look.record.leader,) if look.many else tuple(paths))
        points = np.array([paths[v][k] for v in vehicles if v in paths])
        if not len(points):
            continue
        color = style.EVENT_STYLE[e.kind]["color"]
        artist = _scatter(ax, points, dims, marker="D", s=28, facecolor="none",
                          edgecolor=color, linewidths=1.2, zorder=5)
        artist.set_gid(f"event:{e.kind}")
        look.kinds.add(e.kind)


def trajectory3d(record: FlightRecord, events: Sequence[Event] = (), *, note: str = ""
                 ) -> Figure:
    """The true paths in 3-D and from above, to scale; circles start, squares end."""
    look = _Look(record, events)
    fig = style.new_figure(13, 6.2)
    engine = fig.get_layout_engine()
    if isinstance(engine, ConstrainedLayoutEngine):
        engine.set(wspace=0.08)  # room for the 3-D view's z label
    ax3 = cast(Axes3D, fig.add_subplot(1, 2, 1, projection="3d"))
    top = fig.add_subplot(1, 2, 2)
    paths = {v: record.true_positions(v) for v in record.vehicles}
    for v, p in paths.items():
        if not len(p):
            continue
        look.line(ax3, v, p[:, 0], p[:, 1], zs=p[:, 2])
        look.line(top, v, p[:, 0], p[:, 1])
        for ax, dims in ((ax3, 3), (top, 2)):
            c = look.colors[v]
            _scatter(ax, p[0], dims, color=c, marker="o", s=5 if look.many else 30)
            _scatter(ax, p[-1], dims, color=c, marker="s", s=5 if look.many else 30)
    _mark_paths(look, ax3, paths, record.time, 3)
    _mark_paths(look, top, paths, record.time, 2)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    stretch = style.to_scale(ax3, np.concatenate(list(paths.values())))
    ax3.set_zlabel("z [m]" if stretch == 1.0 else f"z [m], drawn ×{stretch:.3g}")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_aspect("equal", adjustable="datalim")
    top.grid(True, alpha=0.3)
    top.set_title("from above", fontsize=9)
    marks = [Line2D([], [], color="0.4", marker="o", ls="", label="start"),
             Line2D([], [], color="0.4", marker="s", ls="", label="end"),
             Line2D([], [], color="0.4", marker="D", mfc="none", ls="",
                    label="where an event starts")]
    look.legend(fig, [ax3, top], marks)
    scale = ("axes to scale" if stretch == 1.0 else
             f"x and y to scale, z stretched ×{stretch:.3g} in 3-D")
    style.title(fig, f"Trajectories of the formation ({scale})", f"shows: {TRUE}", note)
    return fig


def _error_rows(record: FlightRecord) -> np.ndarray:
    """Formation error of every follower, shape (followers, n, 3), m."""
    return np.array([formation_error(record, f) for f in record.followers]).reshape(
        len(record.followers), len(record), 3)


def _distances(record: FlightRecord, ax: Axes, look: _Look) -> list[Any]:
    """Distances between the true positions: every pair, or the closest ones."""
    t = record.time
    p = np.stack([record.true_positions(v) for v in record.vehicles], axis=1)  # (n, V, 3)
    pairs = list(itertools.combinations(range(len(record.vehicles)), 2))
    handles: list[Any] = []
    if len(pairs) <= FEW_PAIRS:
        for k, (a, b) in enumerate(pairs):
            name = f"{record.vehicles[a]} - {record.vehicles[b]}"
            (line,) = ax.plot(t, np.linalg.norm(p[:, a] - p[:, b], axis=1), lw=0.9,
                              color=style.PAIR_COLORS[k % len(style.PAIR_COLORS)], label=name)
            handles.append(line)
        ax.set_ylabel("distance [m]")
        return handles
    nearest = np.empty((len(record.vehicles), len(t)))
    for i in range(len(record.vehicles)):
        d = np.linalg.norm(p - p[:, i:i + 1], axis=2)
        d[:, i] = np.inf
        nearest[i] = d.min(axis=1)
    handles = style.bands(ax, t, nearest, color="#8c564b", label="nearest neighbour")
    (closest,) = ax.plot(t, nearest.min(axis=0), color="tab:red", lw=1.0,
                         label="closest pair")
    ax.set_ylabel("distance [m]")
    return [*handles, closest]


def separations(record: FlightRecord, events: Sequence[Event] = (), *, note: str = ""
                ) -> Figure:
    """Relative positions per axis (or the formation error), and the distances."""
    look, fig, axes = _time_figure(record, events, (11, 9), 4)
    t = record.time
    leader = record.positions(record.leader)
    few = len(record.followers) <= FEW
    extra: list[Any] = []
    errors = _error_rows(record)
    for i, (ax, axis) in enumerate(zip(axes[:3], "xyz", strict=True)):
        look.mark(ax)
        if few:
            for f in record.followers:
                look.line(ax, f, t, record.positions(f)[:, i] - leader[:, i])
                ax.plot(t, record.separations(f)[:, i], color=look.colors[f], ls="--",
                        lw=0.8)
            ax.set_ylabel(f"{axis}_F - {axis}_L [m]")
        elif look.many:
            extra = style.bands(ax, t, errors[:, :, i], color="tab:blue", label="followers")
            ax.set_ylabel(f"e_{axis} [m]")
        else:
            for j, f in enumerate(record.followers):
                look.line(ax, f, t, errors[j, :, i])
            ax.set_ylabel(f"e_{axis} [m]")
    if few:
        extra = [Line2D([], [], color="0.4", ls="--", lw=0.8, label="desired separation")]
    look.mark(axes[3])
    extra = extra + _distances(record, axes[3], look)
    look.legend(fig, axes, extra, bar=not look.many, leader=False)
    what = ("relative position to the leader" if few else
            "formation error e = p_F - p_L - d per axis")
    style.title(fig, f"Separations: {what}; distances between vehicles",
                f"shows: {MEASURED} (top); distances between {TRUE}", note)
    return fig


def formation_error_figure(record: FlightRecord, events: Sequence[Event] = (), *,
                           note: str = "") -> Figure:
    """``|e|`` per follower over time; with four followers or more, also a heat map."""
    heat = len(record.followers) >= FEW
    look, fig, axes = _time_figure(record, events, (11, 8 if heat else 5), 2 if heat else 1)
    t = record.time
    norms = np.linalg.norm(_error_rows(record), axis=2)  # (followers, n)
    look.mark(axes[0])
    extra: list[Any] = []
    if look.many:
        extra = style.bands(axes[0], t, norms, color="tab:blue", label="followers")
    else:
        for j, f in enumerate(record.followers):
            look.line(axes[0], f, t, norms[j])
    axes[0].set_ylabel("|e| [m]")
    if heat:
        _heat_map(fig, axes[1], t, norms, look)
    look.legend(fig, axes[:1], extra, bar=False, leader=False)
    style.title(fig, "Formation error |e| = |p_F - p_L - d| of each follower",
                f"shows: {MEASURED}", note)
    return fig


def _heat_map(fig: Figure, ax: Axes, t: np.ndarray, norms: np.ndarray, look: _Look) -> None:
    values = style.bin_max(norms)
    if len(t):
        image = ax.imshow(values, aspect="auto", origin="lower", interpolation="nearest",
                          extent=(float(t[0]), float(t[-1]), 0.5, len(norms) + 0.5),
                          cmap="magma_r")
        bar = fig.colorbar(image, ax=ax, location="right", pad=0.01)
        bar.set_label("|e| [m] (largest in each column)", fontsize=8)
    for e in look.events:
        if e.end is None:
            artist = ax.axvline(e.start, color=style.EVENT_STYLE[e.kind]["color"], lw=0.8,
                                ls=style.EVENT_STYLE[e.kind].get("ls", "-"))
            artist.set_gid(f"event:{e.kind}")
    ax.set_ylabel("follower number")
    ax.grid(False)


def _channels(record: FlightRecord, events: Sequence[Event], names: Sequence[str],
              labels: Sequence[str], title_text: str, shows: str, note: str) -> Figure:
    look, fig, axes = _time_figure(record, events, (11, 8.5), len(names))
    t = record.time
    extra: list[Any] = []
    for ax, name, label in zip(axes, names, labels, strict=True):
        look.mark(ax)
        if look.many:
            rows = np.array([record.get(f, name) for f in record.followers])
            extra = style.bands(ax, t, rows, color="tab:blue", label="followers")
            look.line(ax, record.leader, t, record.get(record.leader, name))
        else:
            for v in record.vehicles:
                look.line(ax, v, t, record.get(v, name))
        ax.set_ylabel(label)
    look.legend(fig, axes, extra, bar=False)
    style.title(fig, title_text, shows, note)
    return fig


def controls(record: FlightRecord, events: Sequence[Event] = (), *, note: str = ""
             ) -> Figure:
    """The control inputs the plants get (disturbances included)."""
    return _channels(
        record, events, ("u1", "u2", "u3", "u4"),
        ("u1 = thrust - m g [N]", "u2 yaw [rad/s²]", "u3 pitch [rad/s²]",
         "u4 roll [rad/s²]"),
        "Control inputs", f"shows: {INPUTS}", note)


PWM_SHOWS = ("motor PWM of eq. (22) from the plant inputs: u + tau terms, u = u1 + m g "
             "(sums of SI values, dimensionless)")


def _pwm_grid(record: FlightRecord, events: Sequence[Event], note: str) -> Figure:
    """A few vehicles: one column per vehicle, one row per motor (each its own scale)."""
    look = _Look(record, events)
    n = len(record.vehicles)
    fig = style.new_figure(3.4 * n + 2.4, 8.5)
    axes = np.asarray(fig.subplots(4, n, sharex=True, sharey="col", squeeze=False))
    for j, v in enumerate(record.vehicles):
        for i in range(4):
            ax = axes[i, j]
            look.mark(ax)
            look.line(ax, v, record.time, record.get(v, f"pwm{i + 1}"))
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel(f"PWM M{i + 1} [-]")
        axes[0, j].set_title(v, fontsize=10)
        axes[-1, j].set_xlabel("time [s]")
    look.legend(fig, list(axes.ravel()))
    style.title(fig, "Motor PWM values", PWM_SHOWS, note)
    return fig


def _pwm_bands(record: FlightRecord, events: Sequence[Event], note: str) -> Figure:
    """Many vehicles: the motors as a band per vehicle, and over time."""
    look = _Look(record, events)
    fig = style.new_figure(11, 8.5)
    over_time, per_vehicle = fig.subplots(2, 1)
    t = record.time
    look.mark(over_time)
    for i in range(4):
        look.line(over_time, record.leader, t, record.get(record.leader, f"pwm{i + 1}"))
    rows = np.array([record.get(f, f"pwm{i + 1}") for f in record.followers
                     for i in range(4)])
    extra = style.bands(over_time, t, rows, color="tab:blue", label="follower motors")
    over_time.set_xlabel("time [s]")
    over_time.set_ylabel("PWM [-]")
    over_time.grid(True, alpha=0.3)
    x = np.arange(len(record.vehicles))
    for k, v in enumerate(record.vehicles):
        motors = np.concatenate([record.get(v, f"pwm{i + 1}") for i in range(4)])
        if not len(motors):
            continue
        lo, p5, p95, hi = np.nanpercentile(motors, (0, 5, 95, 100))
        c = look.colors[v]
        per_vehicle.vlines(x[k], lo, hi, color=c, lw=1.0, alpha=0.6)
        per_vehicle.vlines(x[k], p5, p95, color=c, lw=4.0 if len(x) <= 40 else 2.0)
    per_vehicle.set_xticks(x[:: max(1, len(x) // 20)],
                           [record.vehicles[k] for k in x[:: max(1, len(x) // 20)]],
                           rotation=60, fontsize=7)
    per_vehicle.set_ylabel("PWM over the run [-]")
    per_vehicle.grid(True, alpha=0.3)
    ranges = [Line2D([], [], color="0.3", lw=1.0, alpha=0.6, label="per vehicle: min-max"),
              Line2D([], [], color="0.3", lw=4.0, label="per vehicle: 5-95 %")]
    look.legend(fig, [over_time], [*extra, *ranges], bar=False)
    style.title(fig, "Motor PWM values: every motor of every vehicle", PWM_SHOWS, note)
    return fig


def pwm(record: FlightRecord, events: Sequence[Event] = (), *, note: str = "") -> Figure:
    """The motor PWM values of eq. (22): a grid, lines per motor, or bands per vehicle."""
    n = len(record.vehicles)
    if n <= FEW:
        return _pwm_grid(record, events, note)
    if n <= style.MANY:  # one panel per motor, one line per vehicle
        return _channels(record, events, ("pwm1", "pwm2", "pwm3", "pwm4"),
                         tuple(f"PWM M{i} [-]" for i in range(1, 5)), "Motor PWM values",
                         PWM_SHOWS, note)
    return _pwm_bands(record, events, note)


#: file name -> function that draws it
MAKERS: dict[str, Callable[..., Figure]] = dict(zip(FIGURES, (
    positions, trajectory3d, separations, formation_error_figure, controls, pwm),
    strict=True))


def write_figures(record: FlightRecord, folder: Path, *, note: str = "",
                  events: Sequence[Event] = ()) -> list[Path]:
    """Write every figure of :data:`FIGURES` into ``folder``; returns the paths.

    Parameters
    ----------
    record : FlightRecord
        The run.
    folder : Path
        Existing output folder.
    note : str
        A line added to every title (e.g. that the run stopped early).
    events : sequence of Event
        What to mark (:func:`~cosim_formation.report.events.flight_events`).

    """
    folder = Path(folder)
    # a run stopped by a diverging signal has huge values: draw them without warnings
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return [style.save(make(record, events, note=note), folder / name)
                for name, make in MAKERS.items()]
