"""Delay compensation: the leader's sampled model vs scipy, feed-forward, frequency response."""

import numpy as np
import pytest
import scipy.integrate

from cosim_formation.control import analyze, hinf_norm
from cosim_formation.control.compensation import (
    LeaderPredictor,
    extrapolate,
    sampled_closed_loop,
)
from cosim_formation.control.compensation_analysis import (
    compensated_closed_loop,
    error_gain,
    formation_error_response,
    leader_propagation,
)
from cosim_formation.control.properties import pole_errors

H = 0.01


@pytest.fixture(scope="module")
def paper():
    return analyze()


def held_input_flight(leader, x0, r0, rate, steps):
    """The leader's loop integrated by scipy with U = -K (X_k - E r_k) held over each step."""
    A, B, K, E = leader.model.A, leader.model.B, leader.K, leader.E
    x = np.array(x0, dtype=float)
    for k in range(steps):
        u = -K @ (x - E @ (r0 + k * H * rate))
        sol = scipy.integrate.solve_ivp(lambda t, z, u=u: A @ z + B @ u, (0.0, H), x,
                                        method="DOP853", rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
    return x


@pytest.mark.parametrize("rate", [np.zeros(3), np.array([0.02, -0.01, 0.005])],
                         ids=["piecewise-constant", "ramp"])
def test_model_prediction_equals_the_held_input_loop(paper, rate):
    """Over 137 steps without a command change the prediction is the sampled loop exactly."""
    rng = np.random.default_rng(4)
    x0 = rng.normal(scale=0.1, size=12)
    r0 = np.array([0.4, 0.1, 0.4])
    predictor = LeaderPredictor(paper.leader, step=H)
    predicted = predictor.predict(x0, np.concatenate([r0, rate]), 137 * H)
    reference = held_input_flight(paper.leader, x0, r0, rate, 137)
    np.testing.assert_allclose(predicted, reference, rtol=0, atol=1e-11)
    # and it is not the sample held, nor a constant-velocity guess
    assert np.abs(predicted - x0).max() > 1e-2
    guess, _ = extrapolate(x0[None], x0[None, 0:5:2], np.array([1.37]), np.array([1.37]))
    assert np.abs(predicted - guess[0]).max() > 1e-3


def test_sampled_loop_tends_to_the_continuous_one(paper):
    """Phi_cl^N and the continuous e^(A_L a) differ by O(h): a check of both constructions."""
    Phi_cl, _ = sampled_closed_loop(paper.leader, 1e-4)
    Phi, _, _ = leader_propagation(paper.leader, 0.5)
    np.testing.assert_allclose(np.linalg.matrix_power(Phi_cl, 5000), Phi, atol=5e-4)


def test_predictor_refuses_an_age_between_steps(paper):
    predictor = LeaderPredictor(paper.leader, step=H)
    assert predictor.steps(3.0) == 300
    with pytest.raises(ValueError, match="whole number"):
        predictor.steps(0.015)


def test_constant_velocity_extrapolation():
    states = np.zeros((2, 12))
    states[:, 1:6:2] = [[0.01, -0.02, 0.03], [1.0, 0.0, 0.0]]
    states[:, 0:5:2] = [[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]]
    outputs = states[:, 0:5:2].copy()
    x, y = extrapolate(states, outputs, np.array([2.0, 0.5]), np.array([1.0, 0.0]))
    np.testing.assert_array_equal(x[:, 0:5:2], [[1.02, 1.96, 3.06], [0.5, 0.0, 0.0]])
    np.testing.assert_array_equal(y, [[1.01, 1.98, 3.03], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(x[:, 1:6:2], states[:, 1:6:2])


@pytest.mark.parametrize("mode", ["none", "velocity", "model"])
@pytest.mark.parametrize("age", [0.5, 3.0, 8.0])
def test_compensation_is_feed_forward(paper, mode, age):
    """The 27 poles and the paper's -18.4 dB (U -> dY) are those of the design."""
    follower = paper.follower
    A = compensated_closed_loop(follower, mode, age)
    if mode != "none":
        assert np.abs(A - follower.A_cl).max() > 1e-3  # the estimate does enter the law
    assert pole_errors(np.linalg.eigvals(A), np.linalg.eigvals(follower.A_cl)).max() < 1e-9
    aug = follower.augmented
    norm = hinf_norm(A, aug.B, aug.C, np.zeros((3, 4)))
    assert norm.norm == pytest.approx(paper.paper_norm.norm, rel=1e-9)
    # -18.44 dB as docs/control.md quotes it: two decimals, so half a unit (0.005 dB); the
    # value (-18.4403) lies 0.0047 dB inside; round-off of the design and of the norm moves
    # it by ~1e-13 dB
    assert 20 * np.log10(norm.norm) == pytest.approx(-18.44, abs=0.005)


def test_frequency_response_of_the_formation_error(paper):
    """Slow leader motion: the paper's law lags by the delay, compensation removes it."""
    follower, w = paper.follower, np.array([0.002, 0.01])
    undelayed = error_gain(follower, mode="none", delay=0.0, omega=w)
    for delay in (1.0, 3.0):
        none = error_gain(follower, mode="none", delay=delay, omega=w)
        # e ~ (1 - e^{-j w a}) Y_L: the delay adds w * a to the undelayed error
        np.testing.assert_allclose(none, undelayed + w * delay, rtol=2e-2)
        velocity = error_gain(follower, mode="velocity", delay=delay, omega=w)
        model = error_gain(follower, mode="model", delay=delay, omega=w)
        np.testing.assert_allclose(model, undelayed, rtol=1e-2)
        # constant velocity misses the curvature: (w a)^2 / 2 of the motion
        assert (np.abs(velocity - undelayed) <= 0.6 * (w * delay) ** 2).all()
        assert (none > 10 * model).all()
    motion, error = formation_error_response(follower, mode="none", delay=1.0,
                                             omega=np.array([1e-6]))
    np.testing.assert_allclose(motion[0], [0, 1, 0], atol=1e-4)  # DC: the leader follows r
    assert np.abs(error).max() < 1e-5                              # and so does the follower


def test_analyze_reports_the_compensation(tmp_path, capsys):
    import json

    from cosim_formation import cli

    design = tmp_path / "d.toml"
    design.write_text('[design]\ncompensation = "model"\n', encoding="utf-8")
    assert cli.main(["analyze", str(design), "--out", str(tmp_path / "a")]) == 0
    data = json.loads((tmp_path / "a" / "analysis.json").read_text())["compensation"]
    assert data["mode"] == "model"
    for mode in ("none", "velocity", "model"):
        assert data["modes"][mode]["largest_pole_shift"] < 1e-9
        np.testing.assert_allclose(data["modes"][mode]["hinf_norm"], data["design_hinf_norm"],
                                   rtol=1e-9)
    slow = data["omega"].index(0.01)
    assert data["modes"]["none"]["error_per_motion"]["1"][slow] > \
        10 * data["modes"]["model"]["error_per_motion"]["1"][slow]
    assert "Delay compensation (the scenario's: model)" in capsys.readouterr().out
    design.write_text('[design]\ncompensation = "smith"\n', encoding="utf-8")
    assert cli.main(["analyze", str(design), "--out", str(tmp_path / "b")]) == 2
    assert "design.compensation: expected 'none', 'velocity' or 'model'" in \
        capsys.readouterr().err
    assert not (tmp_path / "b").exists()
