"""The Python blocks against closed forms and the control package's laws."""

import numpy as np
import pytest

from cosim_formation.blocks import (
    CommandGenerator,
    FollowerController,
    FormationGeometry,
    InputDisturbance,
    LeaderController,
    MotorMixer,
    OutputDisturbance,
    Ramp,
    Sine,
    Step,
    TimeFunction,
    Waypoints,
    mix,
)
from cosim_formation.control import (
    design_follower,
    design_leader,
    follower_control,
    leader_control,
    linear_model,
)
from cosim_formation.master import Block, Diagram, Master, Port

T = np.linspace(0.0, 10.0, 1001)


class Source(Block):
    def __init__(self, name, f, shape, unit=None):
        super().__init__(name, outputs=[Port("y", shape, unit)])
        self.f = f

    def output(self, t):
        self.y["y"][...] = self.f(t)


def run(blocks, connections, stop=1.0, h=0.1):
    d = Diagram().add(*blocks)
    for a, b in connections:
        d.connect(a, b)
    return Master(d, step=h).run(stop)


@pytest.mark.parametrize("term, closed_form", [
    (Step(2.0, 3.0), lambda t: np.where(t >= 3.0, 2.0, 0.0)),
    (Step(-1.0, 2.0, 1.5), lambda t: np.where((t >= 2.0) & (t < 3.5), -1.0, 0.0)),
    (Ramp(0.5, 1.0), lambda t: np.where(t >= 1.0, 0.5 * (t - 1.0), 0.0)),
    (Ramp(0.5, 1.0, 4.0), lambda t: np.where(t >= 1.0, 0.5 * (np.minimum(t, 4.0) - 1.0), 0.0)),
    (Sine(0.2, 0.3, 0.1, 0.4, 2.0),
     lambda t: np.where(t >= 2.0, 0.4 + 0.2 * np.sin(0.3 * (t - 2.0) + 0.1), 0.0)),
    (Waypoints((1.0, 3.0, 6.0), (0.0, 2.0, -1.0)),
     lambda t: np.interp(t, [1.0, 3.0, 6.0], [0.0, 2.0, -1.0])),
])
def test_time_functions_match_their_closed_forms(term, closed_form):
    np.testing.assert_allclose([term.value_at(t) for t in T], closed_form(T), atol=1e-15)


def test_switch_on_a_communication_point_counts_there():
    # 0.1 * 3 = 0.30000000000000004 and 3 * 0.1 rounds either way: both are "at 0.3"
    step = Step(1.0, 0.3)
    assert step.value_at(3 * 0.1) == 1.0
    assert step.value_at(0.29999999999999993) == 1.0
    assert step.value_at(0.299) == 0.0


def test_held_vector_gives_every_entry_at_every_time():
    from cosim_formation.blocks.sources.timefunctions import HeldVector

    functions = [TimeFunction((Step(1.0, 2.0), Step(-0.5, 4.0, 1.0))),
                 TimeFunction((Step(0.2, 3.0), Sine(1.0, 2.0))), TimeFunction()]
    held = HeldVector(functions)
    for t in T:
        assert held(t).tolist() == [f.value_at(t) for f in functions]


def test_sum_of_terms():
    f = TimeFunction((Step(0.1), Ramp(0.01)))
    np.testing.assert_allclose([f.value_at(t) for t in T], 0.1 + 0.01 * T, atol=1e-15)
    assert f.switch_times() == (0.0,)


def test_motor_mixer_is_eq_22():
    U = np.array([0.3, 0.01, -0.02, 0.05])
    m, g = 0.64, 9.81
    u = U[0] + m * g
    expected = [u + U[2] + U[1], u - U[3] - U[1], u - U[2] + U[1], u + U[3] - U[1]]
    np.testing.assert_allclose(mix(U, mass=m, g=g), expected, rtol=1e-15)
    res = run([Source("s", lambda t: U * (1 + t), (4,), ("N", "rad/s2", "rad/s2", "rad/s2")),
               MotorMixer("mix", mass=m, g=g)], [("s.y", "mix.U")])
    np.testing.assert_allclose(res["mix.pwm"], mix(U * (1 + res.time[:, None]), mass=m, g=g),
                               rtol=1e-14)


def test_controllers_apply_the_control_laws():
    leader = design_leader(linear_model(mass=2.0))
    follower = design_follower(linear_model(mass=0.64), leader)
    rng = np.random.default_rng(1)
    x_l, x_f = rng.normal(size=12), rng.normal(size=12)
    r, d, y_l = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    blocks = [Source("r", lambda t: r, (3,)), Source("xl", lambda t: x_l, (12,)),
              Source("xf", lambda t: x_f, (12,)), Source("d", lambda t: d, (3,)),
              Source("yl", lambda t: y_l, (3,)),
              LeaderController("lc", design=leader), FollowerController("fc", design=follower)]
    res = run(blocks, [("r.y", "lc.r"), ("xl.y", "lc.x"), ("xf.y", "fc.x"),
                       ("xl.y", "fc.xl"), ("yl.y", "fc.yl"), ("d.y", "fc.d")], stop=0.5, h=0.1)
    np.testing.assert_allclose(res["lc.U"][0], leader_control(leader, x=x_l, r=r), rtol=1e-12)
    # the integrator: forward Euler of Y_F - Y_L - d with the inputs at each t_k
    rate = x_f[[0, 2, 4]] - y_l - d
    k = np.arange(len(res))[:, None]
    np.testing.assert_allclose(res["fc.e_y"], k * 0.1 * rate, rtol=1e-12, atol=1e-15)
    expected = follower_control(follower, e_y=k * 0.1 * rate, x_f=x_f, x_l=x_l, separation=d)
    np.testing.assert_allclose(res["fc.U"], expected, rtol=1e-11, atol=1e-12)


def test_disturbances_add_to_inputs_and_to_positions():
    base_u = np.array([1.0, 2.0, 3.0, 4.0])
    base_x = np.arange(12.0)
    ind = InputDisturbance("ind", channels=[TimeFunction((Step(0.5, 0.2),)), TimeFunction(),
                                            TimeFunction(), TimeFunction((Step(-1.0, 0.4, 0.2),))])
    outd = OutputDisturbance("outd", axes=[TimeFunction(), TimeFunction((Step(0.1, 0.3),)),
                                           TimeFunction()])
    res = run([Source("u", lambda t: base_u, (4,), ("N", "rad/s2", "rad/s2", "rad/s2")),
               Source("x", lambda t: base_x, (12,)), ind, outd],
              [("u.y", "ind.u_in"), ("x.y", "outd.x_in")])
    t = res.time
    u = res["ind.u_out"]
    np.testing.assert_allclose(u[:, 0], 1.0 + np.where(t >= 0.2 - 1e-9, 0.5, 0.0))
    np.testing.assert_allclose(u[:, 3], 4.0 - np.where((t >= 0.4 - 1e-9) & (t < 0.6 - 1e-9), 1, 0))
    np.testing.assert_allclose(u[:, 1:3], np.tile([2.0, 3.0], (len(t), 1)))
    x = res["outd.x_out"]
    np.testing.assert_allclose(x[:, 2], 2.0 + np.where(t >= 0.3 - 1e-9, 0.1, 0.0))
    np.testing.assert_allclose(np.delete(x, 2, axis=1), np.tile(np.delete(base_x, 2), (11, 1)))
    np.testing.assert_allclose(res["outd.y_out"], x[:, [0, 2, 4]])


def test_formation_geometry_switches_and_keeps_unnamed_followers():
    geo = FormationGeometry("geo", schedule=[
        (0.0, {"a": [1.0, 0.0, 0.0], "b": [0.0, 1.0, 0.0]}),
        (0.5, {"a": [2.0, 0.0, 0.0]}),
    ])
    res = run([geo], [])
    late = res.time >= 0.5 - 1e-9
    np.testing.assert_allclose(res["geo.a"][:, 0], np.where(late, 2.0, 1.0))
    np.testing.assert_allclose(res["geo.b"], np.tile([0.0, 1.0, 0.0], (len(res), 1)))


def test_command_generator():
    gen = CommandGenerator("cmd", axes=[TimeFunction((Sine(1.0, 2.0),)),
                                        TimeFunction((Ramp(0.5),)), TimeFunction()])
    res = run([gen], [])
    np.testing.assert_allclose(res["cmd.r"][:, 0], np.sin(2.0 * res.time), atol=1e-15)
    np.testing.assert_allclose(res["cmd.r"][:, 1], 0.5 * res.time, atol=1e-15)
    assert not res["cmd.r"][:, 2].any()
