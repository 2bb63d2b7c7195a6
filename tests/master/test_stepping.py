"""The fixed-step master against closed-form answers."""

import numpy as np
import pytest
from mock_blocks import Clock, Constant, Delay, Failing, Gain, Integrator

from cosim_formation.errors import SimulationError
from cosim_formation.master import BlockFailedError, Diagram, Master, Recorder, simulate
from cosim_formation.master.block import Block, Port


def test_chain_of_integrators_is_a_zero_order_hold_cosimulation():
    c, h, n = 1.5, 0.01, 200
    d = Diagram().add(Constant("c", c), Integrator("i1"), Integrator("i2"))
    d.connect("c.y", "i1.u").connect("i1.y", "i2.u")
    res = simulate(d, step=h, stop_time=n * h)
    k = np.arange(n + 1)
    # i1 integrates a constant exactly; i2 sees i1 held at t_k over each step (Jacobi)
    np.testing.assert_allclose(res["i1.y"], c * k * h, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(res["i2.y"], c * h**2 * k * (k - 1) / 2, rtol=1e-12, atol=1e-15)


def test_stateful_blocks_step_together_jacobi():
    # x1' = x2, x2' = -x1 with both integrators reading t_k values: z+ = [[1, h], [-h, 1]] z
    h, n = 0.05, 100
    d = Diagram().add(Integrator("x1", x0=1.0), Integrator("x2"), Gain("neg", -1.0,
                      unit_in="1", unit_out="1"))
    d.connect("x2.y", "x1.u").connect("x1.y", "neg.u").connect("neg.y", "x2.u")
    res = simulate(d, step=h, stop_time=n * h)
    step = np.array([[1.0, h], [-h, 1.0]])
    z = np.array([1.0, 0.0])
    expected = [z]
    for _ in range(n):
        z = step @ z
        expected.append(z)
    np.testing.assert_allclose(np.column_stack([res["x1.y"], res["x2.y"]]), expected,
                               rtol=1e-12, atol=1e-14)


def test_one_step_delay():
    h, n = 0.1, 30
    d = Diagram().add(Clock("c"), Delay("z", x0=-1.0))
    d.connect("c.y", "z.u")
    res = simulate(d, step=h, stop_time=n * h)
    expected = np.concatenate([[-1.0], np.arange(n) * h])
    np.testing.assert_array_equal(res["z.y"], expected)


def test_feedthrough_chain_propagates_within_the_step_in_order():
    log = []
    d = Diagram().add(Gain("g3", 5.0, log=log), Gain("g2", 3.0, log=log),
                      Gain("g1", 2.0, log=log), Clock("c", log=log))
    d.connect("g2.y", "g3.u").connect("g1.y", "g2.u").connect("c.y", "g1.u")
    h, n = 0.25, 8
    res = simulate(d, step=h, stop_time=n * h)
    np.testing.assert_allclose(res["g3.y"], 30.0 * np.arange(n + 1) * h, rtol=1e-15)
    assert log == ["c", "g1", "g2", "g3"] * (n + 1)


def test_time_is_a_step_count_not_a_sum():
    h, n, t0 = 0.1, 1000, 3.0
    d = Diagram().add(Clock("c"))
    res = simulate(d, step=h, stop_time=t0 + n * h, start_time=t0)
    expected = t0 + np.arange(n + 1) * h
    np.testing.assert_array_equal(res["c.y"], expected)
    np.testing.assert_array_equal(res.time, expected)
    assert res["c.y"][-1] == t0 + n * h


def test_period_multiples_hold_outputs_and_step_over_the_whole_period():
    h, n = 0.01, 20
    d = Diagram().add(Constant("one", 1.0), Integrator("slow", period=3),
                      Clock("c"), Gain("zoh", 1.0))
    d.connect("one.y", "slow.u").connect("c.y", "zoh.u")
    d.blocks["zoh"].period = 2
    master = Master(d, step=h)
    res = master.run(n * h)
    k = np.arange(n + 1)
    np.testing.assert_allclose(res["slow.y"], 3 * h * (k // 3), rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(res["zoh.y"], (2 * (k // 2)) * h, rtol=1e-15)


def test_stop_time_must_be_whole_steps():
    d = Diagram().add(Clock("c"))
    with pytest.raises(SimulationError, match="not start time"):
        simulate(d, step=0.3, stop_time=1.0)


def test_failure_mid_run_keeps_the_record_and_terminates_every_block():
    h = 0.01
    good = Integrator("good")
    bad = Failing("bad", fail_step=5)
    later = Integrator("later")
    d = Diagram().add(Constant("one", 1.0), good, bad, later)
    d.connect("one.y", "good.u").connect("one.y", "bad.u").connect("good.y", "later.u")
    with pytest.raises(BlockFailedError) as exc:
        simulate(d, step=h, stop_time=1.0)
    err = exc.value
    assert isinstance(err, SimulationError)
    assert err.block == "bad" and err.phase == "update" and err.step == 5
    assert "block 'bad' failed in update() at t = 0.05 s (step 5)" in str(err)
    assert "update broke" in str(err)
    # rows k = 0..5 were recorded (outputs at t_5 are valid before the update fails)
    assert len(err.result) == 6 and not err.result.complete
    np.testing.assert_allclose(err.result["good.y"], np.arange(6) * h, rtol=1e-13)
    assert good.terminated == bad.terminated == later.terminated == 1


def test_failure_in_output_and_in_initialize():
    d = Diagram().add(Constant("one", 1.0), Failing("bad", fail_step=3, phase="output"))
    d.connect("one.y", "bad.u")
    with pytest.raises(BlockFailedError) as exc:
        simulate(d, step=0.5, stop_time=5.0)
    assert exc.value.phase == "output" and exc.value.step == 3
    assert len(exc.value.result) == 3
    first = Integrator("first")
    broken = Failing("broken", fail_step=0, phase="initialize")
    never = Integrator("never")
    d = Diagram().add(Constant("one", 1.0), first, broken, never)
    for name in ("first", "broken", "never"):
        d.connect("one.y", f"{name}.u")
    with pytest.raises(BlockFailedError, match="block 'broken' failed in initialize"):
        simulate(d, step=0.5, stop_time=5.0)
    assert first.terminated == broken.terminated == 1 and never.terminated == 0


def test_inputs_are_read_only_views_of_their_source():
    class Vandal(Block):
        def __init__(self):
            super().__init__("vandal", inputs=[Port("u", (), "s")], feedthrough=["u"])

        def output(self, t):
            self.u["u"][...] = 0.0

    d = Diagram().add(Clock("c"), Vandal()).connect("c.y", "vandal.u")
    with pytest.raises(BlockFailedError, match="read-only"):
        simulate(d, step=0.1, stop_time=0.1)


def test_check_finite_names_the_signal():
    d = Diagram().add(Constant("big", np.inf), Gain("g", 1.0, unit_in="1", unit_out="1"))
    d.connect("big.y", "g.u")
    master = Master(d, step=0.1, check_finite=True)
    with pytest.raises(BlockFailedError, match=r"signal big\.y is not finite"):
        master.run(1.0)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("bad", [np.nan, -np.inf])
def test_check_finite_names_nan_and_minus_inf_without_warnings(bad):
    d = Diagram().add(Constant("ok", 1.0), Constant("bad", [2.0, bad]))
    master = Master(d, step=0.1, check_finite=True)
    with pytest.raises(BlockFailedError, match=r"signal bad\.y\[1\] is not finite"):
        master.run(1.0)


@pytest.mark.filterwarnings("error")
def test_check_finite_lets_huge_finite_signals_pass_without_warnings():
    # squares of these overflow to inf; they are finite all the same
    d = Diagram().add(Constant("big", [1e300, -1e200, np.finfo(float).max]))
    result = Master(d, step=0.1, check_finite=True).run(1.0)
    assert result.complete
    assert np.all(np.isfinite(result["big.y"]))


def test_state_snapshot_and_reset():
    i = Integrator("i", x0=2.0)
    d = Diagram().add(Constant("one", 1.0), i).connect("one.y", "i.u")
    simulate(d, step=0.1, stop_time=1.0)
    snap = i.get_state()
    assert snap == pytest.approx(3.0)
    i.set_state(10.0)
    assert i.get_state() == 10.0
    i.reset()
    assert i.get_state() == 2.0


def test_a_master_runs_twice_with_the_same_numbers():
    d = Diagram().add(Constant("one", 1.0), Integrator("i1"), Integrator("i2"))
    d.connect("one.y", "i1.u").connect("i1.y", "i2.u")
    master = Master(d, step=0.01, recorder=Recorder(["i2.y"]))
    a = master.run(1.0)
    b = master.run(1.0)
    np.testing.assert_array_equal(a.values, b.values)


def test_a_run_says_how_long_its_phases_took():
    """``Master.timings``: start, steps and stop, each >= 0, together the run's wall time."""
    import time

    class Slow(Block):
        def __init__(self):
            super().__init__("slow", outputs=[Port("y", (), "1")])

        def initialize(self, t0):
            time.sleep(0.05)

        def output(self, t):
            self.y["y"][...] = t

    master = Master(Diagram().add(Slow(), Clock("c")), step=0.1)
    begin = time.perf_counter()
    master.run(1.0)
    wall = time.perf_counter() - begin
    assert set(master.timings) == {"start", "steps", "stop"}
    assert min(master.timings.values()) >= 0.0
    assert master.timings["start"] >= 0.05 > master.timings["steps"]
    assert sum(master.timings.values()) <= wall


class _Fast(Integrator):
    """An integrator that installs its own output and update when it starts (as an FMU does)."""

    def __init__(self, name, *, fail_step=None, phase="update"):
        super().__init__(name)
        self.fail_step, self.phase = fail_step, phase

    def initialize(self, t0):
        super().initialize(t0)
        output, update = type(self).output.__get__(self), type(self).update.__get__(self)

        def fast_output(t):
            if self.phase == "output" and self.fail_step is not None and t >= self.fail_step:
                raise SimulationError(f"{self.name}: output broke")
            output(t)

        def fast_update(t, h):
            if self.phase == "update" and self.fail_step is not None and t >= self.fail_step:
                raise SimulationError(f"{self.name}: update broke")
            update(t, h)

        self.__dict__["output"], self.__dict__["update"] = fast_output, fast_update

    def terminate(self):
        super().terminate()
        self.__dict__.pop("output", None)
        self.__dict__.pop("update", None)


@pytest.mark.parametrize("phase", ["output", "update"])
def test_a_failing_block_with_callables_of_its_own_is_named(phase):
    from cosim_formation.policy import ExecutionPolicy

    d = Diagram().add(Constant("one", 1.0), _Fast("first"), _Fast("second", fail_step=2.0,
                                                                     phase=phase))
    d.connect("one.y", "first.u").connect("one.y", "second.u")
    with pytest.raises(BlockFailedError) as exc:
        simulate(d, step=0.5, stop_time=5.0, policy=ExecutionPolicy(engine="plain"))
    assert exc.value.block == "second" and exc.value.phase == phase and exc.value.step == 4
