"""The figure of a fidelity study: one scenario on several plants.

Top row, one panel per follower: the norm of its formation error ``|p_F - p_L - d|`` (m)
over time on each plant. Bottom: the distance between each vehicle's plant position on
each plant and on the reference plant (m, logarithmic).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from cosim_formation.report import style
from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import formation_error

_PLANT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")
_VEHICLE_STYLES = ("-", "--", ":", "-.")
DPI = 100
#: differences below this are drawn at it (a log axis has no zero), m
FLOOR = 1e-12


def fidelity_figure(records: Mapping[str, FlightRecord], path: str | Path, *,
                    reference: str) -> Path:
    """Draw the comparison and save it as PNG (whole or not at all).

    Parameters
    ----------
    records : mapping of str to FlightRecord
        Plant label -> the run on that plant (same scenario).
    path : path-like
        The PNG file.
    reference : str
        The label the position differences are taken from.

    Returns
    -------
    Path

    """
    ref = records[reference]
    followers = ref.followers
    colors = {label: _PLANT_COLORS[i % len(_PLANT_COLORS)] for i, label in enumerate(records)}
    top = [f"f{i}" for i in range(max(1, len(followers)))]
    fig = Figure(figsize=(4.2 * len(top), 6.6), layout="constrained")
    mosaic: list[list[Any]] = [list(top), ["diff"] * len(top)]
    axes = fig.subplot_mosaic(mosaic)
    for key, follower in zip(top, followers, strict=False):
        ax = axes[key]
        for label, record in records.items():
            error = np.linalg.norm(formation_error(record, follower), axis=1)
            ax.plot(record.time, error, color=colors[label], lw=1.0, label=label)
        ax.set_title(f"{follower}: formation error", fontsize=10)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("|p_F - p_L - d| [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    ax = axes["diff"]
    for label, record in records.items():
        if label == reference:
            continue
        n = min(len(record), len(ref))
        for j, vehicle in enumerate(ref.vehicles):
            delta = record.true_positions(vehicle)[:n] - ref.true_positions(vehicle)[:n]
            ax.semilogy(ref.time[:n], np.maximum(np.linalg.norm(delta, axis=1), FLOOR),
                        color=colors[label], ls=_VEHICLE_STYLES[j % len(_VEHICLE_STYLES)],
                        lw=1.0, label=f"{vehicle}: {label} - {reference}")
    ax.set_title(f"position difference from the {reference} plant", fontsize=10)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|p - p_ref| [m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.suptitle("The same scenario on " + ", ".join(records), fontsize=11)
    return style.save(fig, path, dpi=DPI)
