"""The formation as an SSP 1.0 package: ECOS and our master fly it like our master flies
the scenario.

``scenarios/ssp-formation.toml`` (a Nonlinear leader, a LinearHover and a Nonlinear
follower, a step command, constant separations, links of one and two steps) is exported
with ``export-ssp``; ECOS loads the .ssp and flies it at its base step, our master flies
the same .ssp, and both are compared with our master flying the scenario itself (Python
controllers, the channel block): every signal of the flight the package has (states,
positions, inputs, integrators, the leader's data as received and its ages) at every
step, within 1e-9. A variant puts every channel effect on the links (delays of several
and of fractional steps, loss, a rate, down windows, one never ending, relay by another
follower, a seed above 2**32).
"""

from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from ecos_support import run_ecos
from ssp_support import (
    BAND,
    ecos_difference,
    export,
    loaded_from,
    master_difference,
    scenario_record,
)

from cosim_formation.blocks.units import STATE_NAMES
from cosim_formation.cli import main
from cosim_formation.scenario import load_scenario
from cosim_formation.ssp.loader import read_ssp
from cosim_formation.ssp.package import write_ssp
from cosim_formation.ssp.ssd import PARAMETER_SET

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "ssp-formation.toml"


@pytest.fixture(scope="module")
def scenario_flight(plant_fmus):
    """Our master flying the scenario with the test session's plants: loaded scenario, record."""
    loaded = load_scenario(SCENARIO, fmu_dirs=[plant_fmus["Nonlinear"].parent])
    return loaded, scenario_record(loaded)


@pytest.fixture(scope="module")
def exported(tmp_path_factory, plant_fmus, package_fmus, scenario_flight):
    """The scenario exported by the command line, and its system."""
    out = tmp_path_factory.mktemp("ssp") / "formation.ssp"
    assert main(["export-ssp", str(SCENARIO), "--out", str(out),
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 0
    system = export(scenario_flight[0], package_fmus, out.with_suffix(".again.ssp"))
    return out, system


def test_ecos_flies_the_ssp_like_our_master_flies_the_scenario(scenario_flight, exported):
    _, record = scenario_flight
    out, system = exported
    diff = ecos_difference(system, out, record)
    assert diff.error <= BAND, diff
    # the FMUs carry the values themselves: ECOS without the parameter set flies the same
    assert ecos_difference(system, out, record, parameter_set=None).error <= BAND
    assert diff.compared == len(system.signals) >= 70
    # not a trivial flight: the leader climbs 0.3 m, the followers' integrators are non-zero
    assert np.abs(record.signals["leader.z"][-1] - record.signals["leader.z"][0]) > 0.2
    assert np.abs(record.signals["follower1.e_x"]).max() > 1e-3


def test_our_master_flies_the_ssp_like_the_scenario(scenario_flight, exported):
    _, record = scenario_flight
    out, system = exported
    diff = master_difference(system, out, record)
    assert diff.error <= BAND, diff


def _lossy() -> dict:
    data = tomllib.loads(SCENARIO.read_text())
    data["links"][0]["down"] = [{"start": 2.5}]
    data["links"][1].update(delay_states=0.05, delay_outputs=0.034, loss=0.3, rate=50.0,
                            down=[{"start": 1.0, "end": 2.0}, {"start": 3.5}])
    data["links"].append({"sender": "follower2", "receiver": "follower1",
                          "delay_states": 0.2, "delay_outputs": 0.2})
    data["channel"] = {"relay": "newest"}
    data["simulation"].update(seed=2**40 + 7, record_every=3)  # every third step recorded
    return data


def test_ecos_flies_every_channel_effect_like_our_master(tmp_path, plant_fmus, package_fmus):
    loaded = loaded_from(_lossy(), tmp_path / "lossy.toml", plant_fmus)
    record = scenario_record(loaded)
    system = export(loaded, package_fmus, tmp_path / "lossy.ssp")
    for diff in (ecos_difference(system, tmp_path / "lossy.ssp", record),
                 master_difference(system, tmp_path / "lossy.ssp", record)):
        assert diff.error <= BAND, diff
    # the relay took over on follower1 after its direct link went down at 2.5 s
    ages = record.signals["follower1.age_states"]
    assert ages[-1] > 0.2 and ages[33] == pytest.approx(0.01)  # at t = 0.99 s
    assert record.signals["follower2.age_states"].max() > 0.1  # losses and windows


def test_the_package_is_ssp_1_0_with_fig3_wiring(exported):
    import zipfile

    from fmpy.ssp.ssd import read_ssd

    ssp_file, _ = exported
    ssd = read_ssd(str(ssp_file), validate=True)  # the SSP 1.0 schema
    with zipfile.ZipFile(ssp_file) as zf:
        files = set(zf.namelist())
        channel_ssv = zf.read("ssv/channel.ssv").decode()
    sources = {c.source for c in ssd.system.elements}
    assert sources <= files and all(s.startswith("resources/") for s in sources)
    # one FMU per parameterisation, each stored once: three plants (each vehicle's mass
    # and position), the leader's controller, one follower controller (the followers share
    # a design) and one integrator, two mixers (2 kg, 0.64 kg), channel, command, formation
    assert len([f for f in files if f.endswith(".fmu")]) == len(sources) == 11
    system = read_ssp(ssp_file)
    assert system.base_step == pytest.approx(0.005)  # controller (1) -> plant; mixer (2)
    assert {system.period(c) for c in system.components} == {2}  # every hint is h
    wires = set(system.connections)
    assert (("leader__plant", "theta"), ("channel", "leader__states[9]")) in wires
    assert (("channel", "follower1__leader__outputs[2]"), ("follower1__integrator", "yl_y")) \
        in wires
    assert (("follower2__ctrl", "u3"), ("follower2__plant", "u3")) in wires
    assert (("formation", "follower1[2]"), ("follower1__ctrl", "d_y")) in wires
    assert (("formation", "follower1[2]"), ("follower1__integrator", "d_y")) in wires
    ctrl = next(c for c in system.components if c.name == "follower1__ctrl")
    assert "K_XL[4,12]" in ctrl.parameters
    formation = next(c for c in system.components if c.name == "formation")
    assert float(formation.parameters["follower1__separation[1,2]"]) == -0.15
    assert all((f"ssv/{c.name}.ssv" in files) == bool(c.parameters)
               for c in system.components)
    assert PARAMETER_SET in channel_ssv and '<ssv:Integer value="1"' in channel_ssv


def test_ecos_with_fewer_sub_steps_answers_late(tmp_path, scenario_flight, exported):
    """At the base step h (one sub-step short of the rule) ECOS passes the controllers'
    answers one step late: the base step h / n is what makes the flights agree."""
    _, record = scenario_flight
    _, system = exported
    assert system.sub_steps == 2
    short = replace(system, base_step=system.step / (system.sub_steps - 1))
    write_ssp(short, tmp_path / "short.ssp")
    names = [f"leader__plant::{s}" for s in STATE_NAMES]
    rows = run_ecos({"ssp": tmp_path / "short.ssp"}, parameters=None, inputs=None,
                    step=short.base_step, n_steps=round(short.stop_time / short.base_step),
                    outputs=names)[::short.sub_steps]
    ours = np.column_stack([record.signals[f"leader.{s}"] for s in STATE_NAMES])
    assert np.abs(rows - ours).max() > 1e-4


def test_a_hint_that_is_not_a_whole_number_of_base_steps_is_refused(exported):
    from cosim_formation.ssp.loader import SspError

    system = read_ssp(exported[0])
    plant = next(c for c in system.components if c.name == "leader__plant")
    odd = replace(plant, step_size_hint=0.0075)
    with pytest.raises(SspError, match=r"'leader__plant': step size hint 0.0075 s is not a whole"):
        system.period(odd)


def test_a_plant_built_with_other_defaults_keeps_them_in_the_package(package_fmus,
                                                                     modelica_fmus):
    """A plant FMU of ours with a non-library default (here c_drag) was rebuilt for the
    package from the component's values alone, so the parameter fell back to the library's
    default: the package flew another plant than the master."""
    from cosim_formation.master.forms import FmuComponent

    model = "QuadcopterFormation.Plants.LinearHover"
    library = modelica_fmus.defaults_of(modelica_fmus(model))
    other = modelica_fmus(model, {"c_drag": library["c_drag"] + 0.25})
    assert modelica_fmus.model_of(other) == model
    built = package_fmus(FmuComponent("follower1__plant", other, {"m": 0.7}))
    defaults = modelica_fmus.defaults_of(built)
    assert defaults["c_drag"] == library["c_drag"] + 0.25 and defaults["m"] == 0.7
    assert {k: v for k, v in defaults.items() if k not in ("c_drag", "m")} == \
        {k: v for k, v in library.items() if k not in ("c_drag", "m")}
