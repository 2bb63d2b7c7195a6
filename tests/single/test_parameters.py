"""The scenario FMU's parameters are the scenario's values: changed in the scenario and set
in the FMU (fmpy's ``start_values``), the FMU flies the changed scenario as our master does.

The values the FMU is given are derived from the changed scenario's own diagram by the
exporter's function (:func:`cosim_formation.single.forms.scenario_form`), so every value
that the change touches is set, whatever block it lives in (a mass is the plant's, the
mixer's and the gains'). The changes keep the structure (delays, topology, term layouts):
the FMU is the same, only its parameters move.
"""

from __future__ import annotations

import re

import pytest
from single_support import BAND, REPO, difference, fmpy_rows, master_record, scenario_data

from cosim_formation.scenario.builder import build
from cosim_formation.single.forms import scenario_form

TABLE1 = REPO / "scenarios" / "paper-table1.toml"
#: every kind of value the FMU exposes, and a name pattern of its parameters
KINDS = {
    "link loss": r"^channel\.\w+__loss$",
    "loss seed": r"^channel\.seed(_high|_top)?$",
    "send period (rate)": r"^channel\.\w+__period$",
    "down window": r"^channel\.\w+__down_start\[1\]$",
    "relay policy": r"^channel\.relay$",
    "initial held samples": r"^channel\.\w+_initial\[\d+\]$",
    "input disturbance amplitude": r"^follower\d__in\.u\d__\d__value$",
    "input disturbance time": r"^follower\d__in\.u\d__\d__start$",
    "output disturbance amplitude": r"^follower\d__out\.[xyz]__\d__value$",
    "output disturbance time": r"^follower\d__out\.[xyz]__\d__start$",
    "command": r"^command\.[xyz]__\d__(value|slope)$",
    "separations": r"^formation\.\w+__separation\[\d+,\d+\]$",
    "switch time": r"^formation\.\w*time\w*(\[\d+\])?$",
    "leader's gains": r"^leader__ctrl\.K\[\d+,\d+\]$",
    "followers' gains": r"^followers__ctrl\.follower\d__K_(I|XF|XL)\[\d+,\d+\]$",
    "plant masses": r"^\w+__plant\.m$",
    "initial positions": r"^\w+__plant\.[xyz]0$",
    "mixer masses": r"^\w+__mixer\.mass$",
}


def _changed(data: dict) -> dict:
    """Table 1 with every kind of value changed, the structure kept."""
    for vehicle, mass in zip(data["vehicles"], (2.3, 0.7, 0.6), strict=True):
        vehicle["mass"] = mass
        vehicle["position"] = [p + 0.05 for p in vehicle["position"]]
    data["command"]["x"][0]["value"] = 0.5
    data["command"]["y"][1]["slope"] = 0.02
    data["formation"]["separation"]["follower1"] = [-0.12, -0.18, -0.04]
    data["formation"]["switches"][0]["time"] = 2.0
    for item in data["disturbances"]["input"]:
        item["value"] = [1.5 * v for v in item["value"]]
        item["start"] = [s + 0.2 for s in item["start"]]
    for item in data["disturbances"]["output"]:
        item["value"] = [-v for v in item["value"]]
        item["start"] = [s * 0.8 for s in item["start"]]
    data["links"][1]["loss"] = 0.25
    data["links"][2]["rate"] = 50.0
    data["links"][0]["down"][0]["start"] = 2.5
    data["simulation"]["seed"] = 11
    data["channel"]["relay"] = "shortest"
    return data


def _form(loaded, modelica_fmus):
    return scenario_form(build(loaded), step=loaded.scenario.simulation.step,
                         plants=modelica_fmus.model_in)


def test_every_kind_of_value_changed_in_the_fmu_flies_as_the_changed_scenario(
        scenario_fmus, load_data, modelica_fmus):
    loaded, fmu = scenario_fmus("paper-table1", 2)
    before = _form(loaded, modelica_fmus)
    changed_scenario = load_data(_changed(scenario_data(TABLE1)), "paper-table1-changed")
    after = _form(changed_scenario, modelica_fmus)
    # the same FMU: the same structure, the same parameters
    assert after.fixed == before.fixed
    assert list(after.values()) == list(before.values())
    old = before.values()
    changed = {n: v for n, v in after.values().items() if v != old[n]}
    missing = [kind for kind, pattern in KINDS.items()
               if not any(re.match(pattern, n) for n in changed)]
    assert not missing, f"no parameter of these kinds changed: {missing}"
    exposed = [n for n in old if not any(re.match(p, n) for p in KINDS.values())]
    record = master_record(changed_scenario)
    diff = difference(fmpy_rows(fmu, changed_scenario, start_values=changed), record)
    print(f"{len(changed)} of {len(old)} parameters changed: {diff}")
    assert diff.error <= BAND, diff
    # the change matters: on its defaults the FMU flies the scenario before the change
    assert difference(fmpy_rows(fmu, changed_scenario), record).error > 1e-2
    # what is exposed besides those kinds: the plants' other parameters and tolerance,
    # the ramp's start and stop, term durations, down window ends, the mixer's g
    others = r"(__plant\.\w+|__(start|stop|duration)|__down_end\[1\]|__mixer\.g)$"
    assert not [n for n in exposed if not re.search(others, n)]


@pytest.mark.parametrize("version", [3])
def test_noise_and_model_prediction_follow_their_parameters(version, load_data,
                                                            modelica_fmus, tmp_path):
    """Measurement noise (seeded) and model-based prediction (its matrices from the
    leader's design) in one FMU; their seed, sigma and bias changed in both."""
    from cosim_formation.single.build import build_scenario_fmu

    def noisy(data: dict, sigma: float, seed: int) -> dict:
        data["design"] = {"compensation": "model"}
        data["noise"] = [{"vehicle": "follower2", "sigma": [sigma, 0.02, 0.005],
                          "bias": [0.0, 0.003, 0.0], "seed": seed}]
        return data

    first = load_data(noisy(scenario_data(TABLE1), 0.01, 5), "noisy")
    fmu = build_scenario_fmu(first, tmp_path / "noisy.fmu", fmi_version=version,
                             models=modelica_fmus)
    diff = difference(fmpy_rows(fmu, first), master_record(first))
    # model prediction: the core sums in index order, our master with BLAS
    assert diff.error <= BAND, diff
    second = load_data(noisy(scenario_data(TABLE1), 0.02, 2**40 + 3), "noisy")
    old, new = _form(first, modelica_fmus).values(), _form(second, modelica_fmus).values()
    changed = {n: v for n, v in new.items() if v != old[n]}
    assert {"follower2__noise.sigma[1]", "follower2__noise.seed_high"} <= set(changed)
    assert any(n.startswith("prediction_model.Phi_cl[") for n in old)
    diff = difference(fmpy_rows(fmu, second, start_values=changed), master_record(second))
    assert diff.error <= BAND, diff
