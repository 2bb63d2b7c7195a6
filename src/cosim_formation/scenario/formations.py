"""Scenarios of one leader and N followers: V, line or grid, with star, chain or mesh links.

:func:`formation_scenario` gives the content of a scenario file (a dict that the schema
validates) and :func:`write_scenario` writes it as TOML. The geometry, with the spacing
``a`` (m), follower k = 1..N behind the leader:

- ``"v"``: two wings, odd k to the left, even k to the right, rank ``j = ceil(k / 2)``:
  separation ``(-j a, +-j a, 0)``;
- ``"line"``: ``(-k a, 0, 0)``;
- ``"grid"``: slots of a square grid of ``c = ceil(sqrt(N + 1))`` columns, the leader in
  slot 0: slot k at row ``k // c``, column ``k % c``: ``(-row a, column a, 0)``.

Links (each carries the states and the outputs with the same delay, the link's length in
spacings times ``delay`` seconds, at least one step):

- ``"star"``: the leader to every follower;
- ``"chain"``: every follower from its predecessor (the leader for the first of a line or
  of each V wing, the follower one place ahead otherwise);
- ``"mesh"``: every vehicle to every follower (N^2 links: for small formations).

The followers start at their separations from the leader, which starts at the origin; the
leader climbs to 1 m and moves along x at ``speed`` m/s.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.atomic import write_text_atomically
from cosim_formation.errors import ScenarioError

SHAPES = ("v", "line", "grid")
TOPOLOGIES = ("star", "chain", "mesh")
LEADER = "leader"


def separations(shape: str, followers: int, *, spacing: float) -> np.ndarray:
    """Each follower's desired separation from the leader.

    Parameters
    ----------
    shape : {"v", "line", "grid"}
        The geometry (see the module docstring).
    followers : int
        N >= 1.
    spacing : float
        Distance between neighbouring places, m.

    Returns
    -------
    ndarray, shape (N, 3)
        Separations (x, y, z) in m, follower 1 first.

    """
    _check(shape, SHAPES, "shape")
    k = np.arange(1, followers + 1)
    out = np.zeros((followers, 3))
    if shape == "v":
        rank = (k + 1) // 2
        out[:, 0] = -rank * spacing
        out[:, 1] = np.where(k % 2 == 1, 1.0, -1.0) * rank * spacing
    elif shape == "line":
        out[:, 0] = -k * spacing
    else:
        columns = math.ceil(math.sqrt(followers + 1))
        out[:, 0] = -(k // columns) * spacing
        out[:, 1] = (k % columns) * spacing
    return out


def predecessors(shape: str, followers: int) -> list[int]:
    """The vehicle ahead of each follower in a chain (0: the leader, k: follower k)."""
    _check(shape, SHAPES, "shape")
    if shape == "v":
        return [0 if k <= 2 else k - 2 for k in range(1, followers + 1)]
    return list(range(followers))


def link_count(topology: str, followers: int) -> int:
    """How many links :func:`links` makes of ``topology`` for N = ``followers`` (mesh: N^2)."""
    return followers * followers if topology == "mesh" else followers


def links(shape: str, topology: str, followers: int, *, spacing: float, delay: float,
          step: float) -> list[dict[str, Any]]:
    """The ``[[links]]`` tables of a topology.

    Parameters
    ----------
    shape, topology : str
        See the module docstring.
    followers : int
        N.
    spacing : float
        m.
    delay : float
        Delay per spacing of link length, s.
    step : float
        Base step, s: every delay is a whole number of steps, at least one.

    Returns
    -------
    list of dict
        ``sender``, ``receiver``, ``delay_states``, ``delay_outputs``.

    """
    _check(topology, TOPOLOGIES, "topology")
    places = np.vstack([np.zeros(3), separations(shape, followers, spacing=spacing)])
    names = [LEADER] + [f"follower{k}" for k in range(1, followers + 1)]
    if topology == "star":
        pairs = [(0, k) for k in range(1, followers + 1)]
    elif topology == "chain":
        pairs = [(p, k) for k, p in enumerate(predecessors(shape, followers), start=1)]
    else:
        pairs = [(s, r) for r in range(1, followers + 1) for s in range(followers + 1)
                 if s != r]
    out = []
    for s, r in pairs:
        length = float(np.linalg.norm(places[s] - places[r])) / spacing
        steps = max(1, round(delay * length / step))
        seconds = round(steps * step, 9)
        out.append({"sender": names[s], "receiver": names[r], "delay_states": seconds,
                    "delay_outputs": seconds})
    return out


def formation_scenario(
    *,
    shape: str = "v",
    followers: int = 3,
    topology: str = "star",
    spacing: float = 0.5,
    delay: float = 0.1,
    relay: str = "shortest",
    plant: str = "LinearHover.fmu",
    stop_time: float = 100.0,
    step: float = 0.01,
    speed: float = 0.05,
    seed: int = 0,
) -> dict[str, Any]:
    """The content of a scenario file for a formation of one leader and N followers.

    Parameters
    ----------
    shape : {"v", "line", "grid"}
        The geometry.
    followers : int
        N >= 1.
    topology : {"star", "chain", "mesh"}
        The links.
    spacing : float
        m.
    delay : float
        Link delay per spacing of link length, s.
    relay : {"shortest", "newest", "none"}
        The channel's relay policy.
    plant : str
        Plant FMU file of every vehicle.
    stop_time, step : float
        s.
    speed : float
        The leader's speed along x, m/s.
    seed : int
        Seed of the random generators.

    Returns
    -------
    dict
        Tables of a scenario file (see :mod:`cosim_formation.scenario.schema`).

    Raises
    ------
    ScenarioError
        For an unknown shape, topology or a number of followers below 1.

    """
    _check(shape, SHAPES, "shape")
    _check(topology, TOPOLOGIES, "topology")
    if isinstance(followers, bool) or not isinstance(followers, int) or followers < 1:
        raise ScenarioError(f"followers: expected a whole number >= 1, found {followers!r}")
    seps = separations(shape, followers, spacing=spacing).tolist()
    names = [f"follower{k}" for k in range(1, followers + 1)]
    vehicles = [{"name": LEADER, "role": "leader", "plant": plant, "mass": 2.0,
                 "position": [0.0, 0.0, 0.0]}]
    vehicles += [{"name": n, "role": "follower", "plant": plant, "mass": 0.64,
                  "position": list(sep)} for n, sep in zip(names, seps, strict=True)]
    return {
        "title": f"{shape} formation, {followers} followers, {topology} links",
        "description": (f"One leader and {followers} followers in a {shape} of spacing "
                        f"{spacing} m; {topology} links of {delay} s per spacing; relay "
                        f"{relay}."),
        "vehicles": vehicles,
        "command": {"x": [{"kind": "ramp", "slope": speed}],
                    "z": [{"kind": "step", "value": 1.0}]},
        "formation": {"separation": dict(zip(names, seps, strict=True))},
        "links": links(shape, topology, followers, spacing=spacing, delay=delay, step=step),
        "channel": {"relay": relay},
        "simulation": {"step": step, "stop_time": stop_time, "seed": seed},
        "report": {"settle_time": min(20.0, stop_time)},
    }


def write_scenario(data: Mapping[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write a scenario (the dict of :func:`formation_scenario`) as a TOML file.

    The text of :func:`scenario_text`; the file is written whole or not at all.

    Returns
    -------
    Path
        The file written.

    """
    return write_text_atomically(path, scenario_text(data))


def scenario_text(data: Mapping[str, Any]) -> str:
    """A scenario (parsed-TOML data, no None in it) as TOML text.

    Top-level scalars come first, then tables; a list of tables is written as an array of
    tables, any other list or table inline. Floats are written exactly (``repr``).
    """
    lines: list[str] = []
    tables = {k: v for k, v in data.items() if isinstance(v, Mapping | list)
              and not _inline_list(v)}
    for key, value in data.items():
        if key not in tables:
            lines.append(f"{key} = {_value(value)}")
    for key, value in tables.items():  # an array of tables, or one table
        header, items = (f"[[{key}]]", value) if isinstance(value, list) else (f"[{key}]", [value])
        for item in items:
            lines += ["", header, *(f"{_key(k)} = {_value(v)}" for k, v in item.items())]
    return "\n".join(lines) + "\n"


def _inline_list(value: Any) -> bool:
    return isinstance(value, list) and not (value and all(isinstance(v, Mapping)
                                                          for v in value))


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, str):  # JSON's escapes are TOML's (newlines, quotes, controls)
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    return "[" + ", ".join(_value(v) for v in value) + "]"


def _key(key: Any) -> str:
    """A bare key when it may be one, else a quoted key."""
    text = str(key)
    return text if re.fullmatch(r"[A-Za-z0-9_-]+", text) else json.dumps(text)


def _check(value: str, allowed: tuple[str, ...], key: str) -> None:
    if value not in allowed:
        raise ScenarioError(f"{key}: {value!r} is not allowed (allowed: {', '.join(allowed)})")
