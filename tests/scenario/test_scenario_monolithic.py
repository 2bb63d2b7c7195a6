"""The co-simulation of a scenario agrees with a monolithic scipy simulation of the same loop.

The reference is written here independently of the blocks and the FMUs: the plants of
paper eq. (2) (exact zero-order-hold discretisation with scipy's expm) and eq. (1)
(scipy's DOP853, tight tolerances), all vehicles in one state vector; the same sampled
controllers (gains from the control design), the same transport delays in whole steps,
the same disturbances and the same geometry switch. Under Gauss-Seidel the blocks are
stepped in the builder's order (command, formation, channel, plants, output disturbances,
controllers, input disturbances, mixers): the only block that reads a block stepped before
it is the followers' controller, whose integrator then sees the outputs at t_{k+1}
(backward Euler), which the reference does the same way.
"""

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.flying import fly

H = 0.01
STOP = 5.0
G = 9.81
POS = [0, 2, 4]


def scenario(plant, algorithm="jacobi"):
    return {
        "vehicles": [
            {"name": "leader", "role": "leader", "plant": str(plant), "mass": 2.0,
             "position": [0.1, 0.1, 0.1], "tolerance": 1e-11},
            {"name": "follower1", "role": "follower", "plant": str(plant), "mass": 0.64,
             "position": [0.0, 0.02, 0.03], "tolerance": 1e-11},
            {"name": "follower2", "role": "follower", "plant": str(plant), "mass": 0.64,
             "position": [0.04, 0.01, 0.02], "tolerance": 1e-11},
        ],
        "command": {"x": [{"kind": "sine", "amplitude": 0.2, "omega": 0.3, "bias": 0.4}],
                    "y": [{"kind": "step", "value": 0.1}, {"kind": "ramp", "slope": 0.05}],
                    "z": [{"kind": "step", "value": 0.4}]},
        "formation": {"separation": {"follower1": [-0.1, -0.15, -0.05],
                                     "follower2": [-0.15, -0.1, -0.1]},
                      "switches": [{"time": 3.0,
                                    "separation": {"follower1": [-0.2, -0.3, -0.1]}}]},
        "disturbances": {
            "input": [{"vehicle": "follower1", "value": [0.05, 0.05, 0.05, 0.05],
                       "start": 1.0}],
            "output": [{"vehicle": "follower2", "value": [0.02, 0.01, 0.03],
                        "start": [1.5, 2.0, 2.5]},
                       {"vehicle": "leader", "value": [0.0, 0.02, 0.0], "start": 2.2,
                        "duration": 0.5}],
        },
        "links": [
            {"sender": "leader", "receiver": "follower1", "delay_states": 0.3,
             "delay_outputs": 0.2},
            {"sender": "leader", "receiver": "follower2", "delay_states": 0.1,
             "delay_outputs": 0.4},
        ],
        "simulation": {"step": H, "stop_time": STOP, "seed": 0, "algorithm": algorithm},
    }


def command(t):
    return np.array([0.4 + 0.2 * np.sin(0.3 * t), 0.1 + 0.05 * t, 0.4])


def separation(name, t):
    if name == "follower1":
        return np.array([-0.2, -0.3, -0.1]) if t >= 3.0 - 1e-9 else np.array([-0.1, -0.15, -0.05])
    return np.array([-0.15, -0.1, -0.1])


def input_disturbance(name, t):
    return np.full(4, 0.05) if name == "follower1" and t >= 1.0 - 1e-9 else np.zeros(4)


def output_disturbance(name, t):
    d = np.zeros(3)
    if name == "follower2":
        for i, (value, start) in enumerate(zip([0.02, 0.01, 0.03], [1.5, 2.0, 2.5],
                                               strict=True)):
            if t >= start - 1e-9:
                d[i] = value
    if name == "leader" and 2.2 - 1e-9 <= t < 2.7 - 1e-9:
        d[1] = 0.02
    return d


def linear_rhs(mass):
    def rhs(x, u):
        dx = np.zeros(12)
        dx[0::2] = x[1::2]
        dx[1] = -G * x[8]
        dx[3] = G * x[10]
        dx[5] = u[0] / mass
        dx[7], dx[9], dx[11] = u[1], u[2], u[3]
        return dx
    return rhs


def nonlinear_rhs(mass):
    def rhs(x, u):
        a = u[0] / mass + G
        theta, phi = x[8], x[10]
        dx = np.zeros(12)
        dx[0::2] = x[1::2]
        dx[1] = -a * np.sin(theta)
        dx[3] = a * np.cos(theta) * np.sin(phi)
        dx[5] = a * np.cos(theta) * np.cos(phi) - G
        dx[7], dx[9], dx[11] = u[1], u[2], u[3]
        return dx
    return rhs


def reference(kind, algorithm="jacobi"):
    names = ["leader", "follower1", "follower2"]
    masses = {"leader": 2.0, "follower1": 0.64, "follower2": 0.64}
    start = {"leader": [0.1, 0.1, 0.1], "follower1": [0.0, 0.02, 0.03],
             "follower2": [0.04, 0.01, 0.02]}
    delays = {"follower1": (30, 20), "follower2": (10, 40)}  # steps: states, outputs
    leader = design_leader(linear_model(mass=2.0))
    follower = design_follower(linear_model(mass=0.64), leader)
    rhs = {n: (linear_rhs if kind == "LinearHover" else nonlinear_rhs)(masses[n]) for n in names}
    n_steps = round(STOP / H)
    x = np.zeros((3, 12))
    for i, n in enumerate(names):
        x[i, POS] = start[n]
    x_init = x.copy()
    e = {f: np.zeros(3) for f in names[1:]}
    history = []  # measured leader state at each step
    out = {"U": np.zeros((n_steps + 1, 3, 4)), "X": np.zeros((n_steps + 1, 3, 12))}
    if kind == "LinearHover":
        zoh = {}
        for n in names:
            model = linear_model(mass=masses[n])
            big = np.zeros((16, 16))
            big[:12, :12], big[:12, 12:] = model.A, model.B
            phi = scipy.linalg.expm(big * H)
            zoh[n] = (phi[:12, :12], phi[:12, 12:])
    for k in range(n_steps + 1):
        t = k * H
        measured = x.copy()
        for i, n in enumerate(names):
            measured[i, POS] += output_disturbance(n, t)
        history.append(measured[0].copy())
        u = np.zeros((3, 4))
        u[0] = -leader.K @ (measured[0] - leader.E @ command(t))
        rates = {}
        for i, f in enumerate(names[1:], start=1):
            ds, do = delays[f]
            xl = history[k - ds] if k >= ds else x_init[0]
            yl = (history[k - do] if k >= do else x_init[0])[POS]
            d = separation(f, t)
            rates[f] = measured[i, POS] - yl - d
            if algorithm == "gauss-seidel" and k > 0:  # e_k = e_{k-1} + h rate_k
                e[f] = e[f] + H * rates[f]
            u[i] = (-follower.K_I @ e[f] - follower.K_XF @ (measured[i] - follower.E @ d)
                    - follower.K_XL @ xl)
        for i, n in enumerate(names):
            u[i] += input_disturbance(n, t)
        out["U"][k], out["X"][k] = u, measured
        if k == n_steps:
            break
        for f in names[1:]:
            if algorithm == "jacobi":  # e_{k+1} = e_k + h rate_k
                e[f] = e[f] + H * rates[f]
        if kind == "LinearHover":
            x = np.stack([zoh[n][0] @ x[i] + zoh[n][1] @ u[i] for i, n in enumerate(names)])
        else:
            def monolithic(_, flat, u=u):
                s = flat.reshape(3, 12)
                return np.concatenate([rhs[n](s[i], u[i]) for i, n in enumerate(names)])
            sol = solve_ivp(monolithic, (t, t + H), x.ravel(), method="DOP853",
                            rtol=1e-12, atol=1e-13)
            x = sol.y[:, -1].reshape(3, 12)
    return out


@pytest.mark.parametrize(("kind", "algorithm"), [
    ("LinearHover", "jacobi"), ("Nonlinear", "jacobi"), ("LinearHover", "gauss-seidel")])
def test_cosimulation_matches_monolithic_scipy_reference(kind, algorithm, plant_fmus, write):
    loaded = load_scenario(write(scenario(plant_fmus[kind], algorithm)))
    record, _, _, error = fly(loaded)
    assert error is None
    ref = reference(kind, algorithm)
    names = ["leader", "follower1", "follower2"]
    states = ("x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta", "phi", "dphi")
    for i, n in enumerate(names):
        got_x = record.stack(n, states)
        got_u = record.stack(n, ("u1", "u2", "u3", "u4"))
        np.testing.assert_allclose(got_x, ref["X"][:, i], rtol=0, atol=1e-6, err_msg=n)
        np.testing.assert_allclose(got_u, ref["U"][:, i], rtol=0, atol=1e-6, err_msg=n)
    # the comparison is not trivially small: the disturbances move things
    assert np.ptp(ref["X"][:, 2, 0]) > 0.05
    if algorithm == "gauss-seidel":  # and the algorithms differ by more than the tolerance
        jacobi = reference(kind)
        assert np.max(np.abs(jacobi["U"] - ref["U"])) > 1e-4
