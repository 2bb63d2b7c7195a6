"""ECOS flies the leader's closed loop of plant and controller FMUs like our master.

The leader of Fig. 3 without channel effects: the plant FMU and the LeaderStateFeedback
FMU (gains from the design) wired both ways in ECOS, against our master with the same
plant FMU and the Python LeaderController block, for a constant command.

ECOS 0.7.2 steps every model at once and passes values only after the steps (Jacobi),
so a controller with direct feedthrough answers one step late. Our master evaluates
feedthrough in order at each communication point (the controller sees the plant's state
at t_k). ECOS gives the same trajectory when the controller FMU runs at half the step of
the plant (``step_size_hint``): the controller then sees X(t_k) and answers before the
plant's next step. Single-rate ECOS is shown to lag, so the test notices if that changes.
"""

from __future__ import annotations

import numpy as np
import pytest
from ecos_support import import_ecospy

from cosim_formation.blocks.controllers import LeaderController
from cosim_formation.blocks.controllers.fmu import leader_parameters
from cosim_formation.blocks.units import OUTPUT_UNITS
from cosim_formation.fmu import PlantBlock
from cosim_formation.fmu.plant import OUTPUTS
from cosim_formation.master import Block, Diagram, Master, Port

STEP = 0.01
N_STEPS = 300
COMMAND = {"r_x": 0.4, "r_y": 0.1, "r_z": 0.4}
START = {"m": 2.0, "x0": 0.1, "y0": 0.1, "z0": 0.1}
U_NAMES = ("u1", "u2", "u3", "u4")


class Command(Block):
    def __init__(self) -> None:
        super().__init__("command", outputs=[Port("r", (3,), OUTPUT_UNITS)])

    def output(self, t: float) -> None:
        self.y["r"][...] = list(COMMAND.values())


def master_flight(plant_path, design) -> np.ndarray:
    plant = PlantBlock("plant", plant_path, vector=True, start=START)
    diagram = Diagram().add(Command(), LeaderController("ctrl", design=design), plant)
    diagram.connect("command.r", "ctrl.r").connect("plant.X", "ctrl.x")
    diagram.connect("ctrl.U", "plant.U")
    try:
        return Master(diagram, step=STEP).run(N_STEPS * STEP)["plant.X"]
    finally:
        plant.close()


def ecos_flight(plant_path, controller_path, design, *, controller_step) -> np.ndarray:
    ecos = import_ecospy()
    structure = ecos.EcosSimulationStructure()
    structure.add_model("plant", str(plant_path), STEP)
    structure.add_model("ctrl", str(controller_path), controller_step)
    for name in OUTPUTS:
        structure.make_real_connection(f"plant::{name}", f"ctrl::{name}")
    for name in U_NAMES:
        structure.make_real_connection(f"ctrl::{name}", f"plant::{name}")
    parameters = {f"plant::{k}": v for k, v in START.items()}
    parameters |= {f"ctrl::{k}": v for k, v in {**leader_parameters(design), **COMMAND}.items()}
    structure.add_parameter_set("flight", parameters)
    simulation = ecos.EcosSimulation(structure=structure, step_size=controller_step)
    per_step = round(STEP / controller_step)
    rows = np.empty((N_STEPS + 1, 12))
    try:
        simulation.init(parameter_set="flight")
        for k in range(N_STEPS + 1):
            rows[k] = [simulation.get_real(f"plant::{n}") for n in OUTPUTS]
            if k < N_STEPS:
                simulation.step(per_step)
        simulation.terminate()
    finally:
        simulation.free()
        structure.free()
    return rows


@pytest.mark.parametrize("plant", ["LinearHover", "Nonlinear"])
def test_ecos_flies_the_leader_loop_like_our_master(plant_fmus, controller_fmus, paper_designs,
                                                    plant):
    leader, _ = paper_designs
    ours = master_flight(plant_fmus[plant], leader)
    theirs = ecos_flight(plant_fmus[plant], controller_fmus[2]["LeaderStateFeedback"], leader,
                         controller_step=STEP / 2)
    assert np.abs(theirs - ours).max() <= 1e-9
    assert np.abs(ours[-1] - ours[0]).max() > 0.05  # the leader moved towards the command


def test_single_rate_ecos_answers_one_step_late(plant_fmus, controller_fmus, paper_designs):
    leader, _ = paper_designs
    ours = master_flight(plant_fmus["LinearHover"], leader)
    late = ecos_flight(plant_fmus["LinearHover"], controller_fmus[2]["LeaderStateFeedback"],
                       leader, controller_step=STEP)
    np.testing.assert_allclose(late[:2], ours[:2], rtol=0, atol=1e-12)  # first step alike
    assert np.abs(late - ours).max() > 1e-4
