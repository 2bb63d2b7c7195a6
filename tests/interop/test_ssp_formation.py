"""The formation as an SSP 1.0 package: ECOS and our master fly it like our master flies
the scenario.

``scenarios/ssp-formation.toml`` (a Nonlinear leader, a LinearHover and a Nonlinear
follower, a step command, constant separations, one-step links from the leader and an
inert follower -> follower link) is exported with ``export-ssp``; ECOS loads the .ssp
and flies it, our master flies the same .ssp, and both are compared with our master
flying the scenario itself (Python controllers, the channel block): every state of every
vehicle at every step, and the followers' integrator e_y. The issue asks for 1e-6; the
link FMU's hold is exact to its integrator tolerance (1e-12), so the band here is 1e-9.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from ecos_support import run_ecos

from cosim_formation.blocks.units import STATE_NAMES
from cosim_formation.cli import main
from cosim_formation.scenario import fly, load_scenario
from cosim_formation.ssp.loader import fly_ssp, read_ssp
from cosim_formation.ssp.ssd import PARAMETER_SET

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "ssp-formation.toml"
BAND = 1e-9
AXES = ("x", "y", "z")


@pytest.fixture(scope="module")
def scenario_flight(plant_fmus):
    """Our master flying the scenario with the test session's plants: loaded scenario, record."""
    loaded = load_scenario(SCENARIO, fmu_dirs=[plant_fmus["Nonlinear"].parent])
    record, _, _, error = fly(loaded)
    assert error is None
    return loaded, record


@pytest.fixture(scope="module")
def ssp_file(tmp_path_factory, plant_fmus, controller_fmus):
    """The scenario exported by the command line, with the test session's controller FMUs."""
    out = tmp_path_factory.mktemp("ssp") / "formation.ssp"
    folder = controller_fmus[2]["LeaderStateFeedback"].parent
    assert main(["export-ssp", str(SCENARIO), "--out", str(out), "--controllers", str(folder),
                 "--fmu-dir", str(plant_fmus["Nonlinear"].parent)]) == 0
    return out


def _states(record, vehicles) -> np.ndarray:
    return np.column_stack([record.signals[f"{v}.{s}"] for v in vehicles for s in STATE_NAMES])


def _integrators(record, followers) -> np.ndarray:
    return np.column_stack([record.signals[f"{f}.e_{a}"] for f in followers for a in AXES])


def test_ecos_flies_the_ssp_like_our_master_flies_the_scenario(scenario_flight, ssp_file):
    loaded, record = scenario_flight
    sc = loaded.scenario
    vehicles = [v.name for v in sc.vehicles]
    followers = [f.name for f in sc.followers]
    names = [f"{v}_plant::{s}" for v in vehicles for s in STATE_NAMES]
    names += [f"{f}_integrator::ey_{a}" for f in followers for a in AXES]
    rows = run_ecos({"ssp": ssp_file}, parameters=None, inputs=None,
                    step=sc.simulation.step / 2, n_steps=2 * sc.steps, outputs=names)[::2]
    ours = np.column_stack([_states(record, vehicles), _integrators(record, followers)])
    assert rows.shape == ours.shape
    assert np.abs(rows - ours).max() <= BAND
    # not a trivial flight: the leader moves 0.3 m, the followers' integrators are non-zero
    assert np.abs(ours[-1, :12] - ours[0, :12]).max() > 0.2
    assert np.abs(ours[:, -6:]).max() > 1e-3


def test_our_master_flies_the_ssp_like_the_scenario(scenario_flight, ssp_file):
    loaded, record = scenario_flight
    sc = loaded.scenario
    vehicles = [v.name for v in sc.vehicles]
    followers = [f.name for f in sc.followers]
    result = fly_ssp(ssp_file, every=2)  # base step h/2: record at the plants' steps
    np.testing.assert_allclose(result.time, record.time, rtol=0, atol=1e-12)
    theirs = np.column_stack(
        [result[f"{v}_plant.{s}"] for v in vehicles for s in STATE_NAMES]
        + [result[f"{f}_integrator.ey_{a}"] for f in followers for a in AXES])
    ours = np.column_stack([_states(record, vehicles), _integrators(record, followers)])
    assert np.abs(theirs - ours).max() <= BAND


def test_the_package_is_ssp_1_0_with_fig3_wiring(ssp_file):
    import zipfile

    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp_file), validate=True)  # the SSP 1.0 schema
    with zipfile.ZipFile(ssp_file) as zf:
        files = set(zf.namelist())
    sources = {c.source for c in ssd.system.elements}
    assert sources <= files and all(s.startswith("resources/") for s in sources)
    assert len([f for f in files if f.endswith(".fmu")]) == len(sources) == 6  # stored once
    system = read_ssp(ssp_file)
    periods = {c.name: system.period(c) for c in system.components}
    assert system.base_step == pytest.approx(0.005)
    assert periods["leader_ctrl"] == periods["follower1_ctrl"] == 1
    assert periods["leader_plant"] == periods["follower1_link"] == 2
    wires = set(system.connections)
    assert (("leader_plant", "theta"), ("follower1_link", "theta")) in wires
    assert (("follower1_link", "y_L"), ("follower1_integrator", "yl_y")) in wires
    assert (("follower2_ctrl", "u3"), ("follower2_plant", "u3")) in wires
    ctrl = next(c for c in system.components if c.name == "follower1_ctrl")
    assert float(ctrl.parameters["d_y"]) == -0.15 and "K_XL[4,12]" in ctrl.parameters
    assert all(f"ssv/{c.name}.ssv" in files for c in system.components)
    assert PARAMETER_SET in (zipfile.ZipFile(ssp_file).read("ssv/leader_ctrl.ssv").decode())


def test_ecos_at_the_plants_step_answers_late(scenario_flight, ssp_file):
    """With the base step h (no half step) ECOS passes the controllers' answers one step
    late: the base step of the package (h/2) is what makes the flights agree."""
    loaded, record = scenario_flight
    sc = loaded.scenario
    names = [f"leader_plant::{s}" for s in STATE_NAMES]
    rows = run_ecos({"ssp": ssp_file}, parameters=None, inputs=None,
                    step=sc.simulation.step, n_steps=sc.steps, outputs=names)
    assert np.abs(rows - _states(record, ["leader"])).max() > 1e-4


def test_a_hint_that_is_not_a_whole_number_of_base_steps_is_refused(ssp_file):
    from dataclasses import replace

    from cosim_formation.ssp.loader import SspError

    system = read_ssp(ssp_file)
    odd = replace(system.components[0], step_size_hint=0.0075)
    with pytest.raises(SspError, match=r"'leader_plant': step size hint 0.0075 s is not a whole"):
        system.period(odd)
