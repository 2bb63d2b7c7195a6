"""The master runs FMI 3.0 FMUs: same trajectories as the FMI 2.0 FMUs, state, errors."""

from __future__ import annotations

import numpy as np
import pytest

from cosim_formation.errors import SimulationError
from cosim_formation.fmu import PlantBlock
from cosim_formation.master import Block, Diagram, Master, Port


class Commands(Block):
    """A smooth command U(t) for a plant, or NaN from ``nan_after`` on."""

    def __init__(self, *, nan_after: float = np.inf) -> None:
        super().__init__("commands", outputs=[Port("U", (4,), ("N", "rad/s2", "rad/s2",
                                                                "rad/s2"))])
        self.nan_after = nan_after

    def output(self, t: float) -> None:
        u = [0.3 * np.sin(t), 0.01, -0.005 * np.cos(2 * t), 0.002]
        self.y["U"][...] = np.nan if t >= self.nan_after else u


def fly(path, *, stop=5.0, nan_after=np.inf):
    plant = PlantBlock("plant", path, vector=True, start={"x0": 1.0, "m": 2.0})
    diagram = Diagram().add(Commands(nan_after=nan_after), plant)
    diagram.connect("commands.U", "plant.U")
    try:
        return Master(diagram, step=0.01).run(stop)["plant.X"]
    finally:
        plant.close()


@pytest.mark.parametrize("model", ["LinearHover", "Nonlinear"])
def test_master_gives_the_same_trajectory_with_fmi3_and_fmi2(plant_fmus, fmi3_plant_fmus,
                                                             model):
    fmi2 = fly(plant_fmus[model])
    fmi3 = fly(fmi3_plant_fmus[model])
    assert fmi3.shape == (501, 12)
    assert np.abs(fmi3 - fmi2).max() <= 1e-12
    assert np.abs(fmi3[-1] - fmi3[0]).max() > 0.1


def test_fmi3_block_state_round_trip_and_reset(fmi3_plant_fmus):
    plant = PlantBlock("plant", fmi3_plant_fmus["Nonlinear"], vector=True, start={"x0": 1.5})
    commands = Commands()
    Master(Diagram().add(commands, plant).connect("commands.U", "plant.U"), step=0.5)
    try:
        plant.start(0.0)
        commands.output(0.0)
        plant.update(0.0, 0.5)
        plant.output(0.5)
        at_half = plant.y["X"].copy()
        state = plant.get_state()
        plant.update(0.5, 0.5)
        plant.output(1.0)
        at_one = plant.y["X"].copy()
        plant.set_state(state)
        plant.output(0.5)
        np.testing.assert_array_equal(plant.y["X"], at_half)
        plant.update(0.5, 0.5)
        plant.output(1.0)
        np.testing.assert_array_equal(plant.y["X"], at_one)
        assert not np.array_equal(at_half, at_one)
        plant.reset()
        plant.output(0.0)
        assert plant.y["X"][0] == 1.5 and not np.any(plant.y["X"][1:])
    finally:
        plant.close()


def test_fmi3_step_failure_names_block_function_and_time(fmi3_plant_fmus):
    with pytest.raises(SimulationError) as info:
        fly(fmi3_plant_fmus["LinearHover"], nan_after=0.3)
    message = str(info.value)
    assert "block 'plant'" in message and "fmi3DoStep" in message and "0.3" in message
    assert len(info.value.result) == 31
