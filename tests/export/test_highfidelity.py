"""Plants.HighFidelity run by fmpy against its equations written again (highfidelity_equations).

Co-Simulation with 10 ms communication steps, inputs held over each step; the reference is
DOP853 (rtol = atol = 1e-12) of a rotation-matrix form of the same physics. Tolerance:
1e-6 on every interface output (m, m/s, rad, rad/s), 1e-8 of the hover speed (2.2e-6 rad/s)
on the rotor speeds (measured: 2e-8 on the outputs, 7e-7 rad/s on the rotor speeds).
"""

from __future__ import annotations

import fmpy
import numpy as np
import pytest
from highfidelity_equations import OUTPUTS, PARAMS, hover_speed, initial_state, zoh_reference

STEP = 0.01
TOLERANCE = 1e-6
INPUTS = ("u1", "u2", "u3", "u4", "wind_x", "wind_y", "wind_z")
ROTORS = ("w1", "w2", "w3", "w4")
START = {"x0": 1.0, "y0": -2.0, "z0": 3.0}


def times(stop):
    return np.round(np.arange(0.0, stop + STEP / 2, STEP), 12)


def simulate(path, stop, inputs, *, start=None):
    t = times(stop)
    rows = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in INPUTS])
    rows["time"] = t
    for i, name in enumerate(INPUTS):
        rows[name] = inputs[:, i]
    result = fmpy.simulate_fmu(
        str(path), fmi_type="CoSimulation", stop_time=stop, output_interval=STEP,
        start_values={**START, "tolerance": 1e-10, **(start or {})}, input=rows,
        output=list(OUTPUTS + ROTORS))
    _, first = np.unique(result["time"], return_index=True)
    result = result[first]
    np.testing.assert_allclose(result["time"], t, atol=1e-9)
    return (np.column_stack([result[n] for n in OUTPUTS]),
            np.column_stack([result[n] for n in ROTORS]))


def reference(stop, inputs, params):
    s0 = initial_state(params, position=(START["x0"], START["y0"], START["z0"]))
    return zoh_reference(s0, times(stop), inputs, params)


@pytest.mark.parametrize("mass", [0.64, 0.65, 2.0])
def test_hover_holds_altitude_with_the_hover_rotor_speed(plant_fmus, mass):
    stop = 10.0
    outputs, rotors = simulate(plant_fmus["HighFidelity"], stop,
                               np.zeros((len(times(stop)), 7)), start={"m": mass})
    w_hover = hover_speed({**PARAMS, "m": mass})
    assert np.abs(rotors - w_hover).max() <= 1e-9 * w_hover
    expected = np.zeros(12)
    expected[[0, 2, 4]] = START["x0"], START["y0"], START["z0"]
    assert np.abs(outputs - expected).max() <= 1e-9


def climb_inputs(t):
    u = np.zeros((len(t), 7))
    u[t >= 1.0, 0] = 0.5            # 0.5 N more thrust from t = 1 s
    u[t >= 5.0, 6] = -0.4           # and a downdraft from t = 5 s
    return u


def tilt_inputs(t):
    u = np.zeros((len(t), 7))
    pulse = (t >= 0.5) & (t < 1.0)
    u[pulse, 1:4] = [0.01, 0.02, -0.015]    # yaw, pitch, roll angular accelerations
    u[(t >= 2.0) & (t < 2.5), 1:4] = [-0.01, -0.02, 0.015]
    u[:, 4:6] = [0.3, -0.2]                 # a steady horizontal wind
    u[:, 0] = 0.05 * np.sin(1.3 * t)
    return u


def large_angle_inputs(t):
    """Yaw, pitch and roll to about 0.3 rad together, where the nonlinear terms matter."""
    u = np.zeros((len(t), 7))
    u[t < 0.4, 1:4] = [1.5, 2.0, -1.8]
    u[(t >= 0.4) & (t < 0.8), 1:4] = [-1.5, -2.0, 1.8]
    u[:, 0] = 0.8
    u[:, 4] = 1.0
    return u


CASES = {"climb": (8.0, climb_inputs), "tilt": (6.0, tilt_inputs),
         "large": (2.0, large_angle_inputs)}


@pytest.mark.parametrize("case", sorted(CASES))
def test_matches_the_reference_equations(plant_fmus, case):
    stop, make_inputs = CASES[case]
    inputs = make_inputs(times(stop))
    outputs, rotors = simulate(plant_fmus["HighFidelity"], stop, inputs)
    ref_outputs, ref_rotors = reference(stop, inputs, PARAMS)
    angles = np.abs(ref_outputs[:, [6, 8, 10]]).max(axis=0)    # psi, theta, phi
    moves = {"climb": np.ptp(ref_outputs[:, OUTPUTS.index("z")]) > 1.0,
             "tilt": angles.min() > 0.005, "large": angles.min() > 0.25}
    assert moves[case]   # the comparison is not vacuous
    error = np.abs(outputs - ref_outputs).max(axis=0)
    assert error.max() <= TOLERANCE, dict(zip(OUTPUTS, error, strict=True))
    assert np.abs(rotors - ref_rotors).max() <= 1e-8 * hover_speed(PARAMS)


def test_climb_follows_the_motor_lag(plant_fmus):
    """With no drag the climb has a closed form: each rotor speed relaxes exponentially."""
    stop, u1, tau = 3.0, 0.5, PARAMS["tau_m"]
    t = times(stop)
    inputs = np.zeros((len(t), 7))
    inputs[:, 0] = u1
    outputs, _ = simulate(plant_fmus["HighFidelity"], stop, inputs, start={"c_drag": 0.0})
    p = PARAMS
    w_h, w_c = hover_speed(p), np.sqrt((u1 + p["m"] * p["g"]) / (4 * p["kf"]))
    # thrust = 4 kf w(t)^2 with w = w_c + (w_h - w_c) e^(-t/tau); integrate (T/m - g) twice
    d = w_h - w_c
    e1, e2 = 1 - np.exp(-t / tau), 1 - np.exp(-2 * t / tau)
    k = 4 * p["kf"] / p["m"]
    vz = k * (w_c**2 * t + 2 * w_c * d * tau * e1 + d**2 * tau / 2 * e2) - p["g"] * t
    z = START["z0"] + k * (w_c**2 * t**2 / 2 + 2 * w_c * d * tau * (t - tau * e1)
                           + d**2 * tau / 2 * (t - tau / 2 * e2)) - p["g"] * t**2 / 2
    assert np.abs(outputs[:, OUTPUTS.index("vz")] - vz).max() <= TOLERANCE
    assert np.abs(outputs[:, OUTPUTS.index("z")] - z).max() <= TOLERANCE
    assert z[-1] - z[0] > 1.0   # the climb is real: about u1/m * t^2 / 2


def test_signs_follow_eq_2(plant_fmus):
    """A positive pitch accelerates along -x, a positive roll along +y (dvx = -g theta)."""
    stop = 1.0
    t = times(stop)
    for column, output, sign in ((2, "vx", -1.0), (3, "vy", 1.0)):
        inputs = np.zeros((len(t), 7))
        inputs[:, column] = 0.1
        outputs, _ = simulate(plant_fmus["HighFidelity"], stop, inputs)
        assert sign * outputs[-1, OUTPUTS.index(output)] > 1e-3
