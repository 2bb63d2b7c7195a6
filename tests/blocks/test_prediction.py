"""The prediction block against its references; the command stream; a constant-velocity leader."""

import numpy as np
import pytest
import scipy.linalg

from cosim_formation.blocks import (
    Channel,
    CommandStream,
    Constant,
    FollowerControllers,
    Link,
    Ramp,
    Sine,
    Step,
    Stream,
    TimeFunction,
    Waypoints,
)
from cosim_formation.blocks.controllers import gain_matrix
from cosim_formation.blocks.prediction import LeaderPrediction
from cosim_formation.blocks.units import OUTPUT_UNITS, STATE_UNITS
from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.control.compensation import LeaderPredictor, extrapolate
from cosim_formation.master import Block, Diagram, Master, Port, Recorder

H = 0.01


class Source(Block):
    """Seeded random values of a given shape; ``whole`` draws whole multiples of H >= 0."""

    def __init__(self, name, shape, seed, *, whole=False):
        super().__init__(name, outputs=[Port("y", shape, None)])
        self.rng, self.shape, self.whole = np.random.default_rng(seed), shape, whole

    def output(self, t):
        if self.whole:
            self.y["y"][...] = self.rng.integers(0, 400, size=self.shape) * H
        else:
            self.y["y"][...] = self.rng.normal(size=self.shape)


@pytest.fixture(scope="module")
def leader():
    return design_leader(linear_model(mass=2.0))


@pytest.mark.parametrize("mode", ["velocity", "model"])
def test_prediction_block_equals_its_references(leader, mode):
    followers = ["f0", "f1", "f2"]
    predictor = LeaderPredictor(leader, step=H)
    block = LeaderPrediction("pred", mode=mode, followers=followers, predictor=predictor)
    d = Diagram().add(block)
    ports = [("xl", (12,)), ("yl", (3,)), ("xl_age", ()), ("yl_age", ())]
    ports += [("c", (6,))] if mode == "model" else []
    for i, f in enumerate(followers):
        for j, (port, shape) in enumerate(ports):
            d.add(Source(f"{f}_{port}", shape, seed=10 * i + j, whole="age" in port))
            d.connect(f"{f}_{port}.y", f"pred.{f}__{port}")
    signals = [f"{f}_{p}.y" for f in followers for p, _ in ports]
    signals += [f"pred.{f}__{p}" for f in followers for p in ("xl_hat", "yl_hat")]
    result = Master(d, step=H, recorder=Recorder(signals)).run(0.2)
    for f in followers:
        xl, yl = result[f"{f}_xl.y"], result[f"{f}_yl.y"]
        xa, ya = result[f"{f}_xl_age.y"], result[f"{f}_yl_age.y"]
        if mode == "velocity":
            x_ref, y_ref = extrapolate(xl, yl, xa.reshape(-1), ya.reshape(-1))
        else:
            c = result[f"{f}_c.y"]
            x_ref = np.stack([predictor.predict(x, ci, float(a))
                              for x, ci, a in zip(xl, c, xa.reshape(-1), strict=True)])
            y_ref = x_ref[:, 0:5:2]
        assert np.abs(x_ref - xl).max() > 1e-2
        np.testing.assert_allclose(result[f"pred.{f}__xl_hat"], x_ref, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(result[f"pred.{f}__yl_hat"], y_ref, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("term", [Step(0.3, 1.0, 2.0), Ramp(0.02, 1.0, 4.0),
                                  Sine(0.2, 0.7, 0.3, 0.1, 1.0),
                                  Waypoints((1.0, 2.0, 4.0), (0.0, 1.0, -0.5))],
                         ids=["pulse", "ramp", "sine", "waypoints"])
def test_command_rate_is_the_right_derivative(term):
    f = TimeFunction((term, Step(0.1)))
    stream = CommandStream("c", axes=[f, TimeFunction(), f])
    for t in np.arange(0.0, 6.0, 0.05):
        value = stream.value(float(t))
        assert value[0] == f.value_at(float(t)) and value[1] == 0.0 and value[4] == 0.0
        eps = 1e-7
        numeric = (f.value_at(float(t) + 2 * eps) - f.value_at(float(t) + eps)) / eps
        assert value[3] == pytest.approx(numeric, abs=1e-5), t


class MovingLeader(Block):
    """A leader at constant velocity: X(t) with p = p0 + v t, every other state zero."""

    def __init__(self, name, p0, v):
        super().__init__(name, outputs=[Port("X", (12,), STATE_UNITS),
                                        Port("Y", (3,), OUTPUT_UNITS)])
        self.p0, self.v = np.asarray(p0, float), np.asarray(v, float)

    def state(self, t):
        x = np.zeros(12)
        x[0:5:2], x[1:6:2] = self.p0 + self.v * t, self.v
        return x

    def output(self, t):
        self.y["X"][...] = self.state(t)
        self.y["Y"][...] = self.state(t)[0:5:2]


def undelayed_follower(design, leader, d, x0, steps):
    """The follower's sampled loop, computed apart, with the leader's present state."""
    model = design.model
    n, m = model.B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = model.A, model.B
    F = scipy.linalg.expm(block * H)
    Phi, Gamma = F[:n, :n], F[:n, n:]
    G = gain_matrix(design)
    x, e = np.array(x0, float), np.zeros(3)
    positions = [x[0:5:2].copy()]
    for k in range(steps):
        xl = leader.state(k * H)
        u = G @ np.concatenate([d, e, x, xl])
        e = e + H * (x[0:5:2] - xl[0:5:2] - d)
        x = Phi @ x + Gamma @ u
        positions.append(x[0:5:2].copy())
    return np.array(positions)


@pytest.mark.parametrize("mode", ["velocity", "none"])
def test_extrapolation_removes_the_delay_error_of_a_constant_velocity_leader(
        plant_fmus, leader, mode):
    """1 s old data: the follower flies as if it had the leader's present state (to the
    integrator's tolerance); the paper's law (none) lags by v * 1 s."""
    from cosim_formation.fmu import PlantBlock

    design = design_follower(linear_model(mass=0.64), leader)
    mover = MovingLeader("leader", p0=[0.1, 0.2, 0.3], v=[0.02, -0.01, 0.015])
    d = np.array([-0.1, -0.15, -0.05])
    x0 = np.zeros(12)
    x0[0:5:2] = [0.0, 0.05, 0.25]
    channel = Channel("channel", vehicles=["leader", "f"],
                      streams=[Stream("states", 12, STATE_UNITS),
                               Stream("outputs", 3, OUTPUT_UNITS)],
                      links=[Link("leader", "f", delays={"states": 1.0, "outputs": 1.0})],
                      taps=[("f", "leader")],
                      initial={"leader": {"states": mover.state(0.0),
                                          "outputs": mover.state(0.0)[0:5:2]}}, step=H)
    plant = PlantBlock("f__plant", plant_fmus["LinearHover"], vector=True, tolerance=1e-12,
                       start={"m": 0.64, "g": 9.81, "x0": 0.0, "y0": 0.05, "z0": 0.25})
    dg = Diagram().add(mover, channel, plant, Constant("d", value=d, unit=OUTPUT_UNITS),
                       FollowerControllers("bank", designs={"f": design}))
    dg.connect("leader.X", "channel.leader__states").connect("leader.Y", "channel.leader__outputs")
    if mode == "velocity":
        dg.add(LeaderPrediction("pred", mode="velocity", followers=["f"]))
        for port, src in (("xl", "states"), ("yl", "outputs"), ("xl_age", "states_age"),
                          ("yl_age", "outputs_age")):
            dg.connect(f"channel.f__leader__{src}", f"pred.f__{port}")
        dg.connect("pred.f__xl_hat", "bank.f__xl").connect("pred.f__yl_hat", "bank.f__yl")
    else:
        dg.connect("channel.f__leader__states", "bank.f__xl")
        dg.connect("channel.f__leader__outputs", "bank.f__yl")
    dg.connect("d.y", "bank.f__d").connect("f__plant.X", "bank.f__x")
    dg.connect("bank.f__U", "f__plant.U")
    result = Master(dg, step=H, recorder=Recorder(["f__plant.X"])).run(20.0)
    flown = result["f__plant.X"][:, 0:5:2]
    reference = undelayed_follower(design, mover, d, x0, 2000)
    miss = np.abs(flown - reference).max()
    if mode == "velocity":
        assert miss < 1e-9
    else:
        lag = np.abs(flown[-1] - reference[-1])
        np.testing.assert_allclose(lag, np.abs(mover.v) * 1.0, rtol=0.02)
