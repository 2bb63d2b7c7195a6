"""Every shipped paper scenario and the make-formation formations as SSP packages: ECOS
flies each package, our master flies the scenario, every signal the package has agrees
within 1e-9 — with the package's parameter set applied, and for the paper scenarios also
without it (every FMU carries its component's values as its own defaults).

The scenarios are flown with their events (command terms, geometry switches,
disturbances, down windows) 20 times earlier and a stop time of 5 s, so that a short
flight passes every one of them: the package carries the scenario's values as
parameters, so the same code paths and FMUs serve the full-length flights. Set
``COSIM_SSP_FULL=1`` to fly every paper scenario for its whole stop time instead.
Between them the cases place every block kind in a package: command generator, formation
geometry with switches, input and output disturbances, channel (delays of 1 and 2 s, a
down window, relay, loss and rates in the formations), velocity and model prediction with
the command stream, the mixer.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest
from ssp_support import (
    BAND,
    compressed,
    ecos_difference,
    export,
    loaded_from,
    master_difference,
    scenario_record,
)

from cosim_formation.scenario.formations import formation_scenario

REPO = Path(__file__).resolve().parents[2]
PAPER = sorted((REPO / "scenarios").glob("paper-*.toml"))
FULL = os.environ.get("COSIM_SSP_FULL", "") == "1"
FACTOR = 20.0
STOP = 5.0


def _paper(path: Path, *, model: bool = False) -> dict:
    data = tomllib.loads(path.read_text())
    if model:
        data.setdefault("design", {})["compensation"] = "model"
    if not FULL:
        compressed(data, FACTOR)
        data["simulation"]["stop_time"] = STOP
        data.get("report", {}).pop("settle_time", None)
    return data


def _fly_both(data: dict, tmp_path: Path, plant_fmus, package_fmus, name: str):
    loaded = loaded_from(data, tmp_path / f"{name}.toml", plant_fmus)
    record = scenario_record(loaded)
    system = export(loaded, package_fmus, tmp_path / f"{name}.ssp")
    return system, record, ecos_difference(system, tmp_path / f"{name}.ssp", record)


def test_every_shipped_paper_scenario_is_here():
    assert {p.stem for p in PAPER} >= {
        "paper-table1", "paper-table1-alt-command", "paper-fig6-geometry-switch",
        "paper-fig8-sine", "paper-fig9-extended", "paper-fig10-follower2-perturbation",
        "paper-link-loss-relay", "paper-table1-compensated"}


@pytest.mark.parametrize("path", PAPER, ids=[p.stem for p in PAPER])
def test_ecos_flies_the_paper_scenario_like_our_master(path, tmp_path, plant_fmus,
                                                       package_fmus):
    system, record, diff = _fly_both(_paper(path), tmp_path, plant_fmus, package_fmus,
                                     path.stem)
    bare = ecos_difference(system, tmp_path / f"{path.stem}.ssp", record, parameter_set=None)
    print(f"{path.stem}: ECOS {diff}; without the parameter set {bare}")  # shown with -rP
    assert diff.error <= BAND, diff
    assert bare.error <= BAND, bare
    assert diff.compared == bare.compared == len(system.signals)
    # the package has the states, positions, inputs and PWM values of every vehicle
    for v in record.vehicles:
        assert {f"{v}.x", f"{v}.plant_z", f"{v}.u4", f"{v}.pwm1"} <= set(system.signals)


def test_model_compensation_flies_with_the_command_stream(tmp_path, plant_fmus,
                                                          package_fmus):
    data = _paper(REPO / "scenarios" / "paper-table1.toml", model=True)
    system, _, diff = _fly_both(data, tmp_path, plant_fmus, package_fmus, "model")
    print(f"paper-table1 with model compensation: ECOS {diff}")
    assert diff.error <= BAND, diff
    names = {c.name for c in system.components}
    assert {"command_stream", "prediction_model"} <= names
    assert "follower1.leader_pred_x" in system.signals
    # the feedthrough depth of every block kind (docs/ssp-timing.md)
    kinds = {"command": 0, "formation": 0, "command_stream": 0, "channel": 0,
             "prediction_model": 1, "leader__plant": 0, "leader__ctrl": 1, "leader__mixer": 2,
             "follower1__plant": 0, "follower1__out": 1, "follower1__integrator": 0,
             "follower1__ctrl": 2, "follower1__in": 3, "follower1__mixer": 4}
    assert {c: system.depths[c] for c in kinds} == kinds
    assert system.sub_steps == 4


def test_measurement_noise_flies_in_the_package(tmp_path, plant_fmus, package_fmus):
    """Noise on a follower and on the leader: its FMU, seeded as the block, in ECOS."""
    data = _paper(REPO / "scenarios" / "paper-table1.toml")
    data["noise"] = [{"vehicle": "follower2", "sigma": [0.01, 0.02, 0.005],
                      "bias": [0.0, 0.003, 0.0]},
                     {"vehicle": "leader", "sigma": [0.004, 0.0, 0.0], "seed": 2**40 + 3}]
    system, record, diff = _fly_both(data, tmp_path, plant_fmus, package_fmus, "noise")
    print(f"paper-table1 with measurement noise: ECOS {diff}")
    assert diff.error <= BAND, diff
    assert {"leader__noise", "follower2__noise"} <= {c.name for c in system.components}
    assert "follower2.measured_y" in system.signals
    noise = record.signals["follower2.measured_x"] - record.signals["follower2.x"]
    assert noise.std() > 0.005  # there is noise to compare


def test_our_master_flies_the_table1_package_like_the_scenario(tmp_path, plant_fmus,
                                                               package_fmus):
    data = _paper(REPO / "scenarios" / "paper-table1.toml")
    loaded = loaded_from(data, tmp_path / "t1.toml", plant_fmus)
    record = scenario_record(loaded)
    system = export(loaded, package_fmus, tmp_path / "t1.ssp")
    assert system.sub_steps == 4  # out -> ctrl -> in -> plant (and the mixer, depth 4)
    diff = master_difference(system, tmp_path / "t1.ssp", record)
    assert diff.error <= BAND, diff
    # one sub-step fewer: the input disturbance's answer reaches the plants a step late
    from dataclasses import replace

    from cosim_formation.ssp.package import write_ssp

    short = replace(system, base_step=system.step / 3)
    write_ssp(short, tmp_path / "short.ssp")
    assert ecos_difference(short, tmp_path / "short.ssp", record).error > 1e-4


FORMATIONS = [
    pytest.param("v", 30, "star", "shortest", 2.0, marks=pytest.mark.slow, id="v30-star"),
    pytest.param("line", 6, "chain", "newest", 2.0, id="line6-chain"),
    pytest.param("grid", 3, "mesh", "shortest", 2.0, id="grid3-mesh"),
]


@pytest.mark.parametrize(("shape", "n", "topology", "relay", "stop"), FORMATIONS)
def test_ecos_flies_make_formation_formations(shape, n, topology, relay, stop, tmp_path,
                                              plant_fmus, package_fmus):
    data = formation_scenario(shape=shape, followers=n, topology=topology, spacing=0.5,
                              delay=0.02, relay=relay, plant="LinearHover.fmu",
                              stop_time=stop, step=0.01, seed=5)
    for link in data["links"][::3]:  # loss and a rate on some links
        link.update(loss=0.2, rate=50.0)
    _, record, diff = _fly_both(data, tmp_path, plant_fmus, package_fmus, shape)
    print(f"{shape} {n} {topology}: ECOS {diff}")
    assert diff.error <= BAND, diff
    assert len(record.followers) == n
