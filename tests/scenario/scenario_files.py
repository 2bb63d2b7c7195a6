"""Scenario files for the tests: TOML text from dicts, a small valid scenario."""

from __future__ import annotations

import json
import math
from pathlib import Path


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value if v is not None) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}"
                               for k, v in value.items() if v is not None) + "}"
    raise TypeError(value)


def to_toml(data: dict) -> str:
    """TOML text for a dict (every table written inline; TOML has no null: None is left out)."""
    return "".join(f"{json.dumps(str(k))} = {toml_value(v)}\n" for k, v in data.items()
                   if v is not None)


def base_scenario(plant: Path, *, stop_time: float = 2.0) -> dict:
    """A small valid scenario: a leader and two followers on the given plant."""
    return {
        "vehicles": [
            {"name": "leader", "role": "leader", "plant": str(plant), "mass": 2.0,
             "position": [0.1, 0.1, 0.1], "tolerance": 1e-10},
            {"name": "follower1", "role": "follower", "plant": str(plant), "mass": 0.64,
             "position": [0.0, 0.02, 0.03], "tolerance": 1e-10},
            {"name": "follower2", "role": "follower", "plant": str(plant), "mass": 0.64,
             "position": [0.04, 0.01, 0.02], "tolerance": 1e-10},
        ],
        "command": {"x": [{"kind": "step", "value": 0.4}],
                    "y": [{"kind": "step", "value": 0.1}, {"kind": "ramp", "slope": 0.01}],
                    "z": [{"kind": "step", "value": 0.4}]},
        "formation": {"separation": {"follower1": [-0.1, -0.15, -0.05],
                                     "follower2": [-0.15, -0.1, -0.1]}},
        "links": [
            {"sender": "leader", "receiver": "follower1", "delay_states": 0.3,
             "delay_outputs": 0.2},
            {"sender": "leader", "receiver": "follower2", "delay_states": 0.1,
             "delay_outputs": 0.4},
        ],
        "simulation": {"step": 0.01, "stop_time": stop_time, "seed": 3},
    }
