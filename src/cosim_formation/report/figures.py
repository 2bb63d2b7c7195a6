"""Figures of a formation flight, like the paper's Figs. 4-11.

- ``positions.png``: x, y, z of every vehicle over time, with the leader's command
  (Figs. 4, 6, 8);
- ``trajectory3d.png``: the 3D paths, start and end marked (Figs. 5, 9);
- ``separations.png``: each follower's position relative to the leader per axis, with
  the desired separation, and the distance between every pair of vehicles (Fig. 7);
- ``controls.png``: the control inputs u1..u4 (Fig. 10);
- ``pwm.png``: the motor PWM values of eq. (22) (Fig. 11).

Matplotlib's object interface is used (no pyplot state), so figures can be made from any
thread and nothing is shown on screen.
"""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from cosim_formation.report.record import FlightRecord

FIGURES = ("positions.png", "trajectory3d.png", "separations.png", "controls.png", "pwm.png")
_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
           "tab:pink", "tab:olive", "tab:cyan", "tab:gray")
DPI = 110


def _color(record: FlightRecord, vehicle: str) -> str:
    return _COLORS[record.vehicles.index(vehicle) % len(_COLORS)]


def _title(fig: Figure, text: str, note: str) -> None:
    fig.suptitle(text + (f"\n{note}" if note else ""), fontsize=11)


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    return path


def positions(record: FlightRecord, path: Path, *, note: str = "") -> Path:
    """Positions on the three axes over time, with the leader's command."""
    fig = Figure(figsize=(9, 7.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    t = record.time
    for ax, axis in zip(axes, "xyz", strict=True):
        for v in record.vehicles:
            ax.plot(t, record.get(v, axis), color=_color(record, v), label=v)
        ax.plot(t, record.get(record.leader, f"r_{axis}"), color="black", ls="--", lw=0.8,
                label="command")
        ax.set_ylabel(f"{axis} [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8, ncol=len(record.vehicles) + 1)
    axes[-1].set_xlabel("time [s]")
    _title(fig, "Positions of the formation", note)
    return _save(fig, path)


def trajectory3d(record: FlightRecord, path: Path, *, note: str = "") -> Path:
    """The 3D trajectories; circles mark the start, squares the end."""
    fig = Figure(figsize=(8, 7), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    for v in record.vehicles:
        p = record.positions(v)
        c = _color(record, v)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=c, label=v)
        if len(p):
            ax.scatter(*p[0], color=c, marker="o", s=40)
            ax.scatter(*p[-1], color=c, marker="s", s=40)
    ax.scatter([], [], [], color="gray", marker="o", label="start")
    ax.scatter([], [], [], color="gray", marker="s", label="end")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize=8)
    _title(fig, "Trajectories of the formation", note)
    return _save(fig, path)


def separations(record: FlightRecord, path: Path, *, note: str = "") -> Path:
    """Per-axis positions relative to the leader (desired dashed), and pair distances."""
    fig = Figure(figsize=(9, 9), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    t = record.time
    leader = record.positions(record.leader)
    for i, (ax, axis) in enumerate(zip(axes[:3], "xyz", strict=True)):
        for f in record.followers:
            c = _color(record, f)
            ax.plot(t, record.positions(f)[:, i] - leader[:, i], color=c,
                    label=f"{f} - {record.leader}")
            ax.plot(t, record.separations(f)[:, i], color=c, ls="--", lw=0.8,
                    label=f"desired {f}")
        ax.set_ylabel(f"{axis} rel. [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8, ncol=2)
    for k, (a, b) in enumerate(itertools.combinations(record.vehicles, 2)):
        distance = np.linalg.norm(record.positions(a) - record.positions(b), axis=1)
        axes[3].plot(t, distance, color=_COLORS[(k + 4) % len(_COLORS)], label=f"{a}-{b}")
    axes[3].set_ylabel("distance [m]")
    axes[3].grid(True, alpha=0.3)
    axes[3].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    _title(fig, "Separations between the units", note)
    return _save(fig, path)


def _four_channels(record: FlightRecord, path: Path, names: tuple[str, ...],
                   labels: tuple[str, ...], title: str, note: str) -> Path:
    fig = Figure(figsize=(9, 8.5), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for ax, name, label in zip(axes, names, labels, strict=True):
        for v in record.vehicles:
            ax.plot(record.time, record.get(v, name), color=_color(record, v), label=v, lw=0.9)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8, ncol=len(record.vehicles))
    axes[-1].set_xlabel("time [s]")
    _title(fig, title, note)
    return _save(fig, path)


def controls(record: FlightRecord, path: Path, *, note: str = "") -> Path:
    """The control inputs applied to each plant (disturbances included)."""
    return _four_channels(
        record, path, ("u1", "u2", "u3", "u4"),
        ("u1 thrust - m g [N]", "u2 yaw [rad/s²]", "u3 pitch [rad/s²]", "u4 roll [rad/s²]"),
        "Control inputs", note)


def pwm(record: FlightRecord, path: Path, *, note: str = "") -> Path:
    """The motor PWM values of eq. (22): one column per vehicle (each its own scale)."""
    n = len(record.vehicles)
    fig = Figure(figsize=(4.2 * n + 1, 8.5), layout="constrained")
    axes = np.asarray(fig.subplots(4, n, sharex=True, sharey="col", squeeze=False))
    for j, v in enumerate(record.vehicles):
        for i in range(4):
            ax = axes[i, j]
            ax.plot(record.time, record.get(v, f"pwm{i + 1}"), color=_color(record, v), lw=0.9)
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel(f"PWM M{i + 1}")
        axes[0, j].set_title(v, fontsize=10)
        axes[-1, j].set_xlabel("time [s]")
    _title(fig, "Motor PWM values, eq. (22): u + tau terms (u = u1 + m g)", note)
    return _save(fig, path)


def write_figures(record: FlightRecord, folder: Path, *, note: str = "") -> list[Path]:
    """Write every figure of :data:`FIGURES` into ``folder``; returns the paths."""
    folder = Path(folder)
    makers = (positions, trajectory3d, separations, controls, pwm)
    # a run stopped by a diverging signal has huge values: draw them without warnings
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        return [make(record, folder / name, note=note)
                for make, name in zip(makers, FIGURES, strict=True)]
