"""Short flights of the shipped scenarios that still pass every event.

``compressed(data, factor)`` moves every event of a scenario (command term starts,
stops, durations and waypoint times, geometry switches, disturbance starts and
durations, down windows) ``factor`` times earlier, so that a short flight passes them all;
``short(data)`` does so by :data:`FACTOR` and ends the flight at :data:`STOP`.
"""

from __future__ import annotations

from typing import Any

FACTOR = 20.0
STOP = 5.0


def compressed(data: dict[str, Any], factor: float) -> dict[str, Any]:
    """The scenario's content with every event time divided by ``factor``."""
    def scale(table: dict[str, Any], *keys: str) -> None:
        for key in keys:
            value = table.get(key)
            if isinstance(value, list):
                table[key] = [v / factor for v in value]
            elif isinstance(value, int | float):
                table[key] = value / factor

    for axis in "xyz":
        for term in data["command"].get(axis, []):
            scale(term, "start", "stop", "duration", "times")
    for switch in data.get("formation", {}).get("switches", []):
        scale(switch, "time")
    for kind in ("input", "output"):
        for item in data.get("disturbances", {}).get(kind, []):
            scale(item, "start", "duration")
    for link in data.get("links", []):
        for window in link.get("down", []):
            scale(window, "start", "end")
    return data


def short(data: dict[str, Any]) -> dict[str, Any]:
    """The scenario's content compressed by :data:`FACTOR`, flown for :data:`STOP` s."""
    compressed(data, FACTOR)
    data["simulation"]["stop_time"] = STOP
    data.get("report", {}).pop("settle_time", None)
    return data
