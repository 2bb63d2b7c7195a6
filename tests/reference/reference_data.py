"""The committed reference results and how they are computed.

- ``paper_gains.json``: the leader gain K_L (default method, leader 2 kg) and the follower
  gain K (LQR-PI, follower 0.64 kg) of the paper's design, g = 9.81;
- ``table1_end_state.json``: every recorded signal of ``scenarios/paper-table1.toml`` at
  t = 100 s;
- ``table1_positions.csv``: the three vehicles' positions x, y, z (m) every 1 s.

Floats are written with 17 significant digits, so that a comparison to 1e-9 means what
it says. ``python tests/reference/refresh.py`` rewrites the three files (only when a
change of result is intended: say why in the commit).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.control.paper import PAPER_FOLLOWER_MASS, PAPER_G, PAPER_LEADER_MASS
from cosim_formation.scenario.loader import load_scenario
from cosim_formation.scenario.run import fly

HERE = Path(__file__).resolve().parent
SCENARIO = HERE.parents[1] / "scenarios" / "paper-table1.toml"
GAINS = HERE / "paper_gains.json"
END_STATE = HERE / "table1_end_state.json"
POSITIONS = HERE / "table1_positions.csv"
VEHICLES = ("leader", "follower1", "follower2")
#: Rows of the positions file: every POSITION_EVERY-th step (0.01 s steps: every 1 s).
POSITION_EVERY = 100


def paper_gains() -> dict[str, list[list[float]]]:
    """K_L, shape (4, 12), and the follower's K, shape (4, 27), as nested lists."""
    leader = design_leader(linear_model(mass=PAPER_LEADER_MASS, g=PAPER_G))
    follower = design_follower(linear_model(mass=PAPER_FOLLOWER_MASS, g=PAPER_G), leader)
    return {"leader_method": leader.method,  # type: ignore[dict-item]
            "leader_K": leader.K.tolist(), "follower_K": follower.K.tolist()}


def fly_table1(fmu_dir: Path) -> tuple[dict[str, float], np.ndarray]:
    """Fly Table 1 with the plant FMUs of ``fmu_dir``.

    Returns
    -------
    end_state : dict of str to float
        Every recorded signal at the last step.
    positions : numpy.ndarray
        Shape (101, 10): time (s), then x, y, z (m) of each vehicle, every 1 s.

    """
    record, _, _, error = fly(load_scenario(SCENARIO, fmu_dirs=[fmu_dir]))
    if error is not None:
        raise RuntimeError(f"Table 1 did not fly to the end: {error}")
    end = {name: float(values[-1]) for name, values in sorted(record.signals.items())}
    columns = [record.time] + [record.signals[f"{v}.{a}"] for v in VEHICLES for a in "xyz"]
    return end, np.column_stack(columns)[::POSITION_EVERY]


def position_header() -> list[str]:
    """Column names of the positions file."""
    return ["time"] + [f"{v}.{a}" for v in VEHICLES for a in "xyz"]


def read_positions() -> np.ndarray:
    """The committed positions, shape (101, 10)."""
    with POSITIONS.open(encoding="utf-8") as stream:
        rows = list(csv.reader(stream))
    if rows[0] != position_header():
        raise ValueError(f"{POSITIONS}: unexpected header {rows[0]}")
    return np.array(rows[1:], dtype=float)


def write_all(fmu_dir: Path) -> list[Path]:
    """Recompute and write the three reference files; returns their paths."""
    GAINS.write_text(json.dumps(paper_gains(), indent=1) + "\n", encoding="utf-8")
    end, positions = fly_table1(fmu_dir)
    END_STATE.write_text(json.dumps(end, indent=1) + "\n", encoding="utf-8")
    with POSITIONS.open("w", encoding="utf-8", newline="") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(position_header())
        writer.writerows([[repr(float(v)) for v in row] for row in positions])
    return [GAINS, END_STATE, POSITIONS]
