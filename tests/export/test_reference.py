"""Each plant FMU, run alone by fmpy, against an independent scipy solution of its equations.

Co-Simulation with a 10 ms communication step and Model Exchange (fmpy's CVode), for
constant, step and sinusoidal inputs from non-zero initial positions. In both cases fmpy
holds an input constant between communication points, so the reference (DOP853,
rtol = atol = 1e-12) holds it too. Tolerance: 1e-6 on every state over 10 s.
"""

from __future__ import annotations

import fmpy
import numpy as np
import pytest
from fmpy_driver import held_input_table, input_table, states_at
from plant_equations import INPUTS, RHS, STATES, zoh_reference

STEP = 0.01
STOP = 10.0
TOLERANCE = 1e-6
TIMES = np.round(np.arange(0.0, STOP + STEP / 2, STEP), 12)
START = {"x0": 1.0, "y0": -2.0, "z0": 3.0}


def constant_inputs(t):
    return np.tile([0.3, 0.01, 0.002, -0.0015, 1.0, -0.5, 0.2], (len(t), 1))


def step_inputs(t):
    u = np.zeros((len(t), len(INPUTS)))
    u[t >= 3.0] = [-0.2, 0.0, 0.003, 0.002, 0.0, 0.0, 0.0]
    u[t >= 6.0] = [0.4, -0.02, -0.001, 0.0, 0.0, 0.0, 0.0]
    return u


def sine_inputs(t):
    u = np.zeros((len(t), len(INPUTS)))
    u[:, 0] = 0.2 * np.sin(1.3 * t)
    u[:, 1] = 0.01 * np.cos(0.4 * t)
    u[:, 2] = 0.004 * np.sin(0.7 * t)
    u[:, 3] = -0.003 * np.cos(0.5 * t)
    return u


CASES = {
    # name: (inputs, parameters)
    "constant": (constant_inputs, {"m": 0.64, "c_drag": 0.05}),
    "step": (step_inputs, {"m": 2.0, "c_drag": 0.0}),
    "sine": (sine_inputs, {"m": 0.64, "c_drag": 0.0}),
}


@pytest.fixture(scope="module")
def references():
    cache = {}

    def get(model, case):
        if (model, case) not in cache:
            make_inputs, params = CASES[case]
            s0 = np.zeros(12)
            s0[[0, 2, 4]] = START["x0"], START["y0"], START["z0"]
            cache[model, case] = zoh_reference(RHS[model], s0, TIMES, make_inputs(TIMES),
                                               g=9.81, **params)
        return cache[model, case]

    return get


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("model", ["LinearHover", "Nonlinear"])
def test_co_simulation_matches_scipy(plant_fmus, references, model, case):
    make_inputs, params = CASES[case]
    result = fmpy.simulate_fmu(
        str(plant_fmus[model]), fmi_type="CoSimulation", stop_time=STOP, output_interval=STEP,
        start_values={**START, **params}, input=input_table(TIMES, make_inputs(TIMES)),
        output=list(STATES),
    )
    error = np.abs(states_at(result, TIMES) - references(model, case)).max()
    assert error <= TOLERANCE, f"{model} {case}: max error {error:.3g}"


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("model", ["LinearHover", "Nonlinear"])
def test_model_exchange_matches_scipy(plant_fmus, references, model, case):
    make_inputs, params = CASES[case]
    result = fmpy.simulate_fmu(
        str(plant_fmus[model]), fmi_type="ModelExchange", stop_time=STOP, output_interval=STEP,
        start_values={**START, **params}, input=held_input_table(TIMES, make_inputs(TIMES)),
        output=list(STATES), relative_tolerance=1e-12,
    )
    error = np.abs(states_at(result, TIMES) - references(model, case)).max()
    assert error <= TOLERANCE, f"{model} {case}: max error {error:.3g}"


def test_the_references_move(references):
    """Guard against a vacuous comparison: every case moves the vehicle noticeably."""
    for model in ("LinearHover", "Nonlinear"):
        for case in CASES:
            travel = np.abs(references(model, case)[-1] - references(model, case)[0]).max()
            assert travel > 0.1, (model, case, travel)
