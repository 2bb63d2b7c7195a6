"""ECOS runs each of our plant FMUs with the same inputs and gives our master's outputs.

The same FMU (FMI 2.0, and FMI 3.0 for the paper plants) is run by ECOS, the inputs set
before each step, and by our master with a source block of the same inputs; the twelve
outputs must agree at every communication point to 1e-9.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from ecos_support import run_ecos

from cosim_formation.fmu import PlantBlock
from cosim_formation.fmu.plant import INPUTS, OUTPUTS, WIND
from cosim_formation.master import Block, Diagram, Master, Port

REPO = Path(__file__).resolve().parents[2]
#: every plant model of the Modelica package
PLANTS = (REPO / "modelica/QuadcopterFormation/Plants/package.order").read_text().split()
STEP = 0.01
N_STEPS = 500
START = {"x0": 0.5, "y0": -1.0, "z0": 2.0, "m": 0.64}
NAMES = [*INPUTS, *WIND]


def commands(t: float) -> np.ndarray:
    """u1..u4 and the wind at t (N, rad/s2, m/s): smooth, and a wind step at 2 s."""
    wind = 0.8 if t >= 2.0 else 0.0
    return np.array([0.2 * np.sin(1.3 * t), 0.01 * np.cos(0.4 * t), 0.004 * np.sin(0.7 * t),
                     -0.003 * np.cos(0.5 * t), wind, -0.5 * wind, 0.1 * wind])


class Commands(Block):
    def __init__(self) -> None:
        super().__init__("commands", outputs=[Port("U", (4,), None), Port("wind", (3,), None)])

    def output(self, t: float) -> None:
        u = commands(t)
        self.y["U"][...] = u[:4]
        self.y["wind"][...] = u[4:]


def master_outputs(path) -> np.ndarray:
    plant = PlantBlock("plant", path, vector=True, wind=True,
                       start={**START, "c_drag": 0.05})
    diagram = Diagram().add(Commands(), plant)
    diagram.connect("commands.U", "plant.U").connect("commands.wind", "plant.wind")
    try:
        return Master(diagram, step=STEP).run(N_STEPS * STEP)["plant.X"]
    finally:
        plant.close()


def ecos_outputs(path) -> np.ndarray:
    return run_ecos(
        {"plant": path},
        parameters={f"plant::{k}": v for k, v in {**START, "c_drag": 0.05}.items()},
        inputs=lambda t: {f"plant::{n}": v for n, v in zip(NAMES, commands(t), strict=True)},
        step=STEP, n_steps=N_STEPS, outputs=[f"plant::{n}" for n in OUTPUTS])


def check(path):
    ours = master_outputs(path)
    theirs = ecos_outputs(path)
    assert theirs.shape == ours.shape == (N_STEPS + 1, 12)
    assert np.abs(theirs - ours).max() <= 1e-9
    assert np.abs(ours[-1] - ours[0]).max() > 0.1  # the vehicle moved


@pytest.mark.parametrize("model", PLANTS)
def test_ecos_runs_our_fmi2_plant_like_our_master(plant_fmus, model):
    check(plant_fmus[model])


@pytest.mark.parametrize("model", ["LinearHover", "Nonlinear"])
def test_ecos_runs_our_fmi3_plant_like_our_master(fmi3_plant_fmus, model):
    check(fmi3_plant_fmus[model])
