"""Model Exchange FMUs as blocks: a bouncing ball (state events), a time event, against the
closed form and fmpy's CVode.

Tolerances: the integration runs at rtol 1e-10; heights agree with the closed form to 1e-6 m
(event location and integration), and with fmpy (CVode, rtol 1e-8) to 1e-4 m.
"""

import fmpy
import numpy as np
import pytest

from cosim_formation import cli
from cosim_formation.errors import FMUError
from cosim_formation.fmu import FMUBlock
from cosim_formation.master import Diagram, simulate

G, E, H0 = 9.81, 0.7, 1.0


def ball_height(t, *, g=G, e=E, h0=H0):
    """Closed form of the bouncing ball's height at the times ``t``."""
    t = np.asarray(t, dtype=float)
    t_hit = np.sqrt(2 * h0 / g)
    impacts, speeds = [t_hit], [e * g * t_hit]          # impact times, speeds after them
    while impacts[-1] < t.max():
        impacts.append(impacts[-1] + 2 * speeds[-1] / g)
        speeds.append(e * speeds[-1])
    h = h0 - 0.5 * g * t**2
    for ti, vi in zip(impacts, speeds, strict=False):
        after = t >= ti
        dt = t[after] - ti
        h[after] = vi * dt - 0.5 * g * dt**2
    return h, np.array(impacts)


def _fly(path, stop=2.0, h=0.01, **kwargs):
    block = FMUBlock("ball", path, inputs=[], tolerance=1e-10, **kwargs)
    try:
        return simulate(Diagram().add(block), step=h, stop_time=stop)
    finally:
        block.close()


def test_the_only_interface_is_chosen_and_the_ball_bounces_as_the_closed_form(c_fmus):
    block = FMUBlock("ball", c_fmus["Ball2"])
    assert block.interface == "me"
    block.close()
    res = _fly(c_fmus["Ball2"])
    ref, impacts = ball_height(res.time)
    np.testing.assert_allclose(res["ball.h"], ref, atol=1e-6)
    expected = np.searchsorted(impacts, res.time, side="right")
    # the bounce count switches at the communication point after each impact
    assert np.abs(res["ball.bounces"] - expected).max() <= 1
    assert res["ball.bounces"][-1] == 4


def test_the_ball_equals_fmpy_cvode(c_fmus):
    res = _fly(c_fmus["Ball2"])
    ref = fmpy.simulate_fmu(str(c_fmus["Ball2"]), stop_time=2.0, output_interval=0.01,
                            relative_tolerance=1e-8)
    common = np.searchsorted(ref["time"], res.time)
    assert np.allclose(ref["time"][common], res.time)
    np.testing.assert_allclose(res["ball.h"], ref["h"][common], atol=1e-4)


def test_a_time_event_changes_the_velocity_at_its_time(c_fmus):
    res = _fly(c_fmus["Ball2"], stop=0.3, start={"t_kick": 0.105, "dv": 2.0})
    t = res.time
    v = np.where(t < 0.105, -G * t, -G * t + 2.0)
    np.testing.assert_allclose(res["ball.v"], v, atol=1e-8)


def test_fmu_simulate_runs_a_model_exchange_fmu(c_fmus, tmp_path):
    out = tmp_path / "ball.csv"
    assert cli.main(["fmu", "simulate", str(c_fmus["Ball2"]), "--interface", "me",
                     "--out", str(out)]) == 0
    table = np.genfromtxt(out, delimiter=",", names=True)
    ref, _ = ball_height(table["time"])
    np.testing.assert_allclose(table["h"], ref, atol=1e-5)       # default rtol 1e-8
    assert cli.main(["fmu", "simulate", str(c_fmus["Ball2"]), "--interface", "cs"]) == 2


def test_asking_for_an_interface_the_fmu_lacks_is_refused(c_fmus):
    with pytest.raises(FMUError, match=r"Ball2\.fmu: has no coSimulation interface"):
        FMUBlock("ball", c_fmus["Ball2"], interface="cs")


def test_an_fmi3_model_exchange_ball_bounces_and_ends_the_run_itself(c_fmus):
    res = _fly(c_fmus["Ball3"])
    ref, impacts = ball_height(res.time)
    np.testing.assert_allclose(res["ball.h"], ref, atol=1e-6)
    assert res.ended is None and res["ball.bounces"][-1] == 4
    ended = _fly(c_fmus["Ball3"], start={"max_bounces": 2})
    # the second impact is at 1.0837 s: the step from 1.08 s ends the run, as complete
    assert ended.complete and ended.end_time == pytest.approx(1.08)
    assert "asked to end the simulation at t = 1.08 s" in ended.ended
    np.testing.assert_allclose(ended["ball.h"], ref[:len(ended)], atol=1e-6)
    assert impacts[1] == pytest.approx(1.0837, abs=1e-4)


def test_the_fmi3_ball_equals_fmpy(c_fmus):
    res = _fly(c_fmus["Ball3"])
    ref = fmpy.simulate_fmu(str(c_fmus["Ball3"]), stop_time=2.0, output_interval=0.01,
                            relative_tolerance=1e-8)
    common = np.searchsorted(ref["time"], res.time)
    assert np.allclose(ref["time"][common], res.time)
    np.testing.assert_allclose(res["ball.h"], ref["h"][common], atol=1e-4)
