"""Helpers of the sweep tests: small scenarios and campaigns as TOML, child processes."""


from __future__ import annotations

import json
from pathlib import Path

import psutil


def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}"
                               for k, v in value.items()) + "}"
    raise TypeError(value)


def to_toml(data: dict) -> str:
    """TOML text of a dict, every table inline."""
    return "".join(f"{json.dumps(str(k))} = {toml_value(v)}\n" for k, v in data.items())


def base_scenario(plant: Path, *, stop_time: float = 3.0) -> dict:
    """A short flight of a leader and two followers on the given plant."""
    vehicle = {"role": "follower", "plant": str(plant), "mass": 0.64}
    return {
        "vehicles": [
            {**vehicle, "name": "leader", "role": "leader", "mass": 2.0,
             "position": [0.1, 0.1, 0.1]},
            {**vehicle, "name": "follower1", "position": [0.0, 0.02, 0.03]},
            {**vehicle, "name": "follower2", "position": [0.04, 0.01, 0.02]},
        ],
        "command": {"x": [{"kind": "step", "value": 0.4}],
                    "y": [{"kind": "ramp", "slope": 0.05}],
                    "z": [{"kind": "step", "value": 0.4}]},
        "formation": {"separation": {"follower1": [-0.1, -0.15, -0.05],
                                     "follower2": [-0.15, -0.1, -0.1]}},
        "links": [
            {"sender": "leader", "receiver": "follower1", "delay_states": 0.2,
             "delay_outputs": 0.2},
            {"sender": "leader", "receiver": "follower2", "delay_states": 0.2,
             "delay_outputs": 0.2},
            {"sender": "follower2", "receiver": "follower1", "delay_states": 0.1,
             "delay_outputs": 0.1},
        ],
        "design": {"follower_mass": 0.64},
        "simulation": {"step": 0.01, "stop_time": stop_time, "seed": 3},
        "report": {"settle_time": 1.0},
    }


def small_campaign(**changes) -> dict:
    """A campaign of 2 x 2 grid points x 2 runs over delay and loss, random masses."""
    campaign = {
        "title": "test campaign",
        "base": "base.toml",
        "runs": 2,
        "seed": 11,
        "parameters": [
            {"name": "delay", "key": ["links[*].delay_states", "links[*].delay_outputs"],
             "kind": "grid", "values": [0.0, 0.5]},
            {"name": "loss", "key": "links[*].loss", "kind": "grid", "values": [0.0, 0.6]},
            {"name": "m1", "key": "vehicles[follower1].mass", "kind": "uniform",
             "low": 0.6, "high": 0.7},
        ],
        "report": {"limit": 0.02, "x": "delay", "y": "loss"},
    }
    campaign.update(changes)
    return campaign



def child_processes() -> list:
    """Processes started by this one that still run, as command lines.

    Python's multiprocessing resource tracker is left out: one per interpreter, it ends
    with the interpreter.
    """
    alive = []
    for process in psutil.Process().children(recursive=True):
        try:
            command = process.cmdline()
        except psutil.NoSuchProcess:
            continue
        if process.is_running() and "multiprocessing.resource_tracker" not in " ".join(command):
            alive.append(command)
    return alive
