"""Observers: one mechanism for the recorder, checks and progress."""

import numpy as np
import pytest
from mock_blocks import Clock, Constant, Failing, Integrator

from cosim_formation.master import BlockFailedError, Diagram, Master, Recorder
from cosim_formation.master.observers import (
    FiniteCheck,
    Observer,
    OutOfBoundsError,
    ProgressBar,
    WallTimeBudget,
)


class Log(Observer):
    def __init__(self, period=1, fail_at=None):
        self.period = period
        self.fail_at = fail_at
        self.calls = []

    def start(self, master, t0, steps):
        self.calls.append(("start", t0, steps))
        self.values = master.buffer

    def step(self, k, t):
        self.calls.append(("step", k, t))
        if k == self.fail_at:
            raise OutOfBoundsError(f"refused at step {k}")

    def stop(self, k, t, error):
        self.calls.append(("stop", k, type(error).__name__ if error else None))


def _ramp():
    return Diagram().add(Constant("one", 1.0), Integrator("i")).connect("one.y", "i.u")


def test_hooks_are_called_at_their_period_in_order():
    log = Log(period=3)
    master = Master(Diagram().add(Clock("c")), step=0.5, observers=[log])
    master.run(5.0)
    assert log.calls[0] == ("start", 0.0, 10)
    assert [c[1] for c in log.calls if c[0] == "step"] == [0, 3, 6, 9]
    assert [c[2] for c in log.calls if c[0] == "step"] == [0.0, 1.5, 3.0, 4.5]
    assert log.calls[-1] == ("stop", 10, None)
    assert isinstance(master.observers[-1], Recorder)


def test_an_observer_stops_the_run_and_the_rows_before_are_kept():
    log = Log(fail_at=4)
    master = Master(_ramp(), step=0.1, observers=[log])
    with pytest.raises(BlockFailedError, match="refused at step 4") as info:
        master.run(1.0)
    result = info.value.result
    assert not result.complete and len(result) == 4  # the refused row is not recorded
    np.testing.assert_allclose(result["i.y"], 0.1 * np.arange(4))
    assert log.calls[-1] == ("stop", 4, "BlockFailedError")


def test_observers_are_stopped_after_a_block_failure():
    log = Log()
    d = Diagram().add(Constant("one", 1.0), Failing("f", fail_step=2)).connect("one.y", "f.u")
    with pytest.raises(BlockFailedError):
        Master(d, step=0.1, observers=[log]).run(1.0)
    assert log.calls[-1][0] == "stop" and log.calls[-1][2] == "BlockFailedError"


class Bar:
    def __init__(self):
        self.n = 0
        self.closed = False

    def update(self, n):
        self.n += n

    def close(self):
        self.closed = True


def test_progress_bar_reaches_the_last_multiple_and_is_closed():
    bar = Bar()
    Master(_ramp(), step=0.01, observers=[ProgressBar(bar, period=7)]).run(1.0)
    assert bar.n == 98 and bar.closed


class Bounded(FiniteCheck):
    def weights(self, master):
        bounds = np.full(master.buffer.shape, np.inf)
        offset, _ = master.slots["i.y"]
        bounds[offset] = 0.55
        return bounds


@pytest.mark.parametrize("fast", [True, False])
def test_bounds_stop_at_the_first_step_outside(fast):
    check = Bounded(fast=fast)  # fast=False: the plain method, reference of the closures
    with pytest.raises(BlockFailedError, match=r"signal i\.y = 0\.6 is outside ±0\.55") as info:
        Master(_ramp(), step=0.1, observers=[check]).run(1.0)
    assert info.value.step == 6 and info.value.time == pytest.approx(0.6)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("fast", [True, False])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_bounds_also_catch_non_finite_unbounded_signals(bad, fast):
    d = Diagram().add(Constant("one", 1.0), Integrator("i"), Constant("bad", [0.0, bad]))
    d.connect("one.y", "i.u")
    with pytest.raises(BlockFailedError, match=r"signal bad\.y\[1\] is not finite"):
        Master(d, step=0.1, observers=[Bounded(fast=fast)]).run(1.0)


def test_wall_time_budget_stops_the_run():
    with pytest.raises(BlockFailedError, match="wall-time budget of 1e-09 s is spent"):
        Master(_ramp(), step=0.1, observers=[WallTimeBudget(1e-9, period=1)]).run(1.0)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("fast", [True, False])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_the_finite_check_stops_at_the_first_non_finite_signal(bad, fast):
    """No bound anywhere: an infinite signal is caught at once, on both paths."""
    d = Diagram().add(Constant("bad", [0.0, bad]))
    with pytest.raises(BlockFailedError, match=r"signal bad\.y\[1\] is not finite") as info:
        Master(d, step=0.1, observers=[FiniteCheck(fast=fast)]).run(1.0)
    assert info.value.step == 0
