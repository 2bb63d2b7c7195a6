"""The controller blocks of the SSP package, each against its law with random inputs:
FollowerFeedback gives follower_control, TrackingErrorIntegrator advances by forward
Euler; and LinkHold of the Controllers package (a one-step hold for other tools; the
packages carry the channel FMU instead) delivers its input one step late."""

from __future__ import annotations

import numpy as np
from test_controller_fmus import AXES, STATES, instance

from cosim_formation.blocks.controllers.fmu import follower_parameters
from cosim_formation.control import follower_control

H = 0.01


def test_follower_feedback_gives_follower_control(controller_fmus, paper_designs):
    _, follower = paper_designs
    rng = np.random.default_rng(7)
    with instance(controller_fmus[2]["FollowerFeedback"],
                  follower_parameters(follower)) as (_, put, read):
        for _ in range(10):
            x_f, x_l, e_y, d = (rng.normal(size=12), rng.normal(size=12), rng.normal(size=3),
                                rng.normal(size=3))
            put({**dict(zip(STATES, x_f, strict=True)),
                 **{f"{n}_L": v for n, v in zip(STATES, x_l, strict=True)},
                 **{f"ey_{a}": v for a, v in zip(AXES, e_y, strict=True)},
                 **{f"d_{a}": v for a, v in zip(AXES, d, strict=True)}})
            expected = follower_control(follower, e_y=e_y, x_f=x_f, x_l=x_l, separation=d)
            assert np.abs(read(["u1", "u2", "u3", "u4"]) - expected).max() <= \
                1e-12 * max(1.0, np.abs(expected).max())


def test_integrator_advances_by_forward_euler(controller_fmus):
    rng = np.random.default_rng(8)
    with instance(controller_fmus[2]["TrackingErrorIntegrator"], {}) as (fmu, put, read):
        e_y = np.zeros(3)
        for k in range(10):
            y_f, y_l, d = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
            put({**dict(zip(AXES, y_f, strict=True)),
                 **{f"yl_{a}": v for a, v in zip(AXES, y_l, strict=True)},
                 **{f"d_{a}": v for a, v in zip(AXES, d, strict=True)}})
            np.testing.assert_allclose(read(["ey_x", "ey_y", "ey_z"]), e_y, rtol=0, atol=1e-13)
            fmu.doStep(k * H, H)
            e_y = e_y + H * (y_f - y_l - d)


def test_link_hold_delivers_the_input_one_step_late(controller_fmus):
    rng = np.random.default_rng(9)
    start = {"T": H / 100, "tolerance": 1e-12, "x0": 0.1, "y0": -0.2, "z0": 0.3}
    received = [f"{n}_L" for n in STATES]
    with instance(controller_fmus[2]["LinkHold"], start) as (fmu, put, read):
        held = np.array([0.1, 0, -0.2, 0, 0.3, 0, 0, 0, 0, 0, 0, 0])  # before any arrives
        for k in range(10):
            sent = rng.normal(size=12)
            put(dict(zip(STATES, sent, strict=True)))
            np.testing.assert_allclose(read(received), held, rtol=0, atol=1e-11)
            fmu.doStep(k * H, H)
            held = sent
