"""A V formation of N followers with one event of each kind, for the figure tests."""

from __future__ import annotations

from typing import Any

from cosim_formation.scenario.formations import formation_scenario

#: formation sizes the figures are checked for
SIZES = (3, 10, 100)


def eventful_formation(followers: int, *, stop_time: float = 6.0, step: float = 0.02,
                       delay: float = 0.1
                       ) -> dict[str, Any]:
    """V of ``followers`` (star links) plus: the leader -> follower1 link down from 40 %
    of the flight to 80 % (follower2 relays to follower1), a geometry switch at 50 %, an
    input disturbance on follower2 and an output disturbance on the last follower."""
    data = formation_scenario(shape="v", followers=followers, topology="star", spacing=0.5,
                              delay=delay, relay="newest", plant="LinearHover.fmu",
                              stop_time=stop_time, step=step, seed=0)
    down, back = round(0.4 * stop_time, 6), round(0.8 * stop_time, 6)
    for link in data["links"]:
        if link["sender"] == "leader" and link["receiver"] == "follower1":
            link["down"] = [{"start": down, "end": back}]
    data["links"].append({"sender": "follower2", "receiver": "follower1",
                          "delay_states": 0.1, "delay_outputs": 0.1})
    separation = data["formation"]["separation"]
    data["formation"]["switches"] = [{
        "time": round(0.5 * stop_time, 6),
        "separation": {f: [1.2 * c for c in d] for f, d in separation.items()}}]
    last = f"follower{followers}"
    data["disturbances"] = {
        "input": [{"vehicle": "follower2", "value": [0.5, 0.0, 0.0, 0.0],
                   "start": round(0.2 * stop_time, 6), "duration": round(0.1 * stop_time, 6)}],
        "output": [{"vehicle": last, "value": [0.2, 0.0, 0.0],
                    "start": round(0.6 * stop_time, 6), "duration": round(0.05 * stop_time, 6)}],
    }
    data["report"] = {"settle_time": round(0.5 * stop_time, 6)}
    return data
