"""A short formation flight for the accuracy tests: every kind of input, delayed links."""

STOP = 4.0
TAU_S, TAU_O = 0.3, 0.2


def scenario(plant, delays=(TAU_S, TAU_O)):
    return {
        "vehicles": [
            {"name": "leader", "role": "leader", "plant": str(plant), "mass": 2.0,
             "position": [0.1, 0.1, 0.1]},
            {"name": "follower1", "role": "follower", "plant": str(plant), "mass": 0.64,
             "position": [0.0, 0.02, 0.03]},
        ],
        "command": {"x": [{"kind": "step", "value": 0.4}],
                    "y": [{"kind": "step", "value": 0.1},
                          {"kind": "ramp", "slope": 0.05, "start": 0.5}],
                    "z": [{"kind": "step", "value": 0.3, "start": 1.0}]},
        "formation": {"separation": {"follower1": [-0.1, -0.15, -0.05]},
                      "switches": [{"time": 2.0,
                                    "separation": {"follower1": [-0.2, -0.3, -0.1]}}]},
        "disturbances": {
            "input": [{"vehicle": "follower1", "value": [0.05, 0.02, 0.01, 0.03],
                       "start": 1.5},
                      {"vehicle": "leader", "value": [0.1, 0.0, 0.01, 0.0], "start": 0.8}],
            "output": [{"vehicle": "follower1", "value": [0.02, 0.01, 0.03],
                        "start": [1.2, 2.5, 3.0]}],
        },
        "links": [{"sender": "leader", "receiver": "follower1", "delay_states": delays[0],
                   "delay_outputs": delays[1]}],
        "simulation": {"step": 0.01, "stop_time": STOP},
    }


def scaled(data, factor):
    """Every position, command, separation and disturbance times ``factor``."""
    for v in data["vehicles"]:
        v["position"] = [p * factor for p in v["position"]]
    for terms in data["command"].values():
        for term in terms:
            for key in ("value", "slope"):
                if key in term:
                    term[key] *= factor
    f = data["formation"]
    f["separation"] = {k: [x * factor for x in v] for k, v in f["separation"].items()}
    for sw in f["switches"]:
        sw["separation"] = {k: [x * factor for x in v] for k, v in sw["separation"].items()}
    for kind in ("input", "output"):
        for item in data["disturbances"][kind]:
            item["value"] = [x * factor for x in item["value"]]
    return data
