"""The continuous reference against an independent matrix-exponential solution.

The linear loop with delayed leader data is not a delay equation once the leader's
delayed state is carried as states of its own: z(t) = X_L(t - tau) obeys the leader's
closed loop driven by r(t - tau) from t = tau on (and holds X_L(0) before, as the channel
does). The whole loop [X_L, X_F, e, z_s, z_o, t, 1] is then linear with constant matrices
between switch times and is solved exactly there with scipy.linalg.expm.
"""

import itertools
import re

import numpy as np
import pytest
import scipy.linalg
from accuracy_files import STOP, TAU_O, TAU_S, scaled, scenario

from cosim_formation.accuracy.reference import ContinuousLoop
from cosim_formation.accuracy.source_times import LinkTimes, source_times
from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import load_scenario

G = 9.81
POS = [0, 2, 4]


def step(t, start):
    return 1.0 if t >= start else 0.0


def command(t):
    return np.array([0.4, 0.1 + 0.05 * max(t - 0.5, 0.0), 0.3 * step(t, 1.0)])


def separation(t):
    return np.array([-0.2, -0.3, -0.1]) if t >= 2.0 else np.array([-0.1, -0.15, -0.05])


def w_leader(t):
    return np.array([0.1, 0.0, 0.01, 0.0]) * step(t, 0.8)


def w_follower(t):
    return np.array([0.05, 0.02, 0.01, 0.03]) * step(t, 1.5)


def v_follower(t):
    return np.array([0.02 * step(t, 1.2), 0.01 * step(t, 2.5), 0.03 * step(t, 3.0)])


def expm_solution(times, taus):
    leader = design_leader(linear_model(mass=2.0))
    follower = design_follower(linear_model(mass=0.64), leader)
    mL, mF = linear_model(mass=2.0), linear_model(mass=0.64)
    K_L, E_L = leader.K, leader.E
    K_I, K_XF, K_XL, E_F = follower.K_I, follower.K_XF, follower.K_XL, follower.E
    C = mF.C
    AL = mL.A - mL.B @ K_L
    n = 12 + 12 + 3 + 12 + 12  # X_L, X_F, e, z_s, z_o
    xl0 = np.zeros(12)
    xl0[POS] = [0.1, 0.1, 0.1]
    xf0 = np.zeros(12)
    xf0[POS] = [0.0, 0.02, 0.03]
    L, F, EI, S, YO = (slice(0, 12), slice(12, 24), slice(24, 27), slice(27, 39),
                     slice(39, 51))

    def system(t):
        """M and b(t) of dZ/dt = M Z + b(t) at t (b affine in t between switches)."""
        M = np.zeros((n, n))
        b = np.zeros(n)
        M[L, L] = AL
        b[L] = mL.B @ (K_L @ E_L @ command(t) + w_leader(t))
        for sl, tau in ((S, taus[0]), (YO, taus[1])):
            if t >= tau:  # the delayed copy runs the leader's loop tau later
                M[sl, sl] = AL
                b[sl] = mL.B @ (K_L @ E_L @ command(t - tau) + w_leader(t - tau))
        held_s, held_o = t < taus[0], t < taus[1]
        d = separation(t)
        # u_F = -K_I e - K_XF (X_F + P v - E d) - K_XL xl + w_F
        M[F, F] = mF.A - mF.B @ K_XF
        M[F, EI] = -mF.B @ K_I
        pv = np.zeros(12)
        pv[POS] = v_follower(t)
        b[F] = mF.B @ (-K_XF @ (pv - E_F @ d) + w_follower(t))
        if held_s:
            b[F] += -mF.B @ K_XL @ xl0
        else:
            M[F, S] = -mF.B @ K_XL
        # de = C (X_F + P v) - C z_o - d
        M[EI, F] = C
        b[EI] = v_follower(t) - d
        if held_o:
            b[EI] -= C @ xl0
        else:
            M[EI, YO] = -C
        return M, b

    switches = {0.5, 0.8, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0}
    breaks = sorted({*switches, *(s + tau for s in switches for tau in taus), *taus}
                    | {0.0, STOP})
    breaks = [t for t in breaks if 0.0 <= t <= STOP]
    z = np.concatenate([xl0, xf0, np.zeros(3), xl0, xl0, [0.0, 1.0]])
    out = {}
    todo = sorted(times)
    for a, b_ in itertools.pairwise(breaks):
        if b_ - a < 1e-12:
            continue
        ta, tb = a + (b_ - a) / 3, a + 2 * (b_ - a) / 3
        M, ba = system(ta)
        _, bb = system(tb)
        slope = (bb - ba) / (tb - ta)
        big = np.zeros((n + 2, n + 2))
        big[:n, :n] = M
        big[:n, n] = slope                   # b(t) = b0 + slope * t, with t a state
        big[:n, n + 1] = ba - slope * ta
        big[n, n + 1] = 1.0
        while todo and todo[0] <= b_ + 1e-12:
            t = todo.pop(0)
            out[t] = (scipy.linalg.expm(big * (t - a)) @ z)[:24]
        z = scipy.linalg.expm(big * (b_ - a)) @ z
    return out


@pytest.mark.parametrize("delays", [(TAU_S, TAU_O), (0.0, 0.0)],
                         ids=["transport-delays", "delay-free"])
def test_continuous_reference_matches_the_matrix_exponential(delays, linear_fmu, write):
    loaded = load_scenario(write(scenario(linear_fmu, delays)))
    solution = ContinuousLoop(loaded, plant="linear").solve()
    times = np.linspace(0.0, STOP, 81)
    exact = expm_solution(times, delays)
    want_l = np.array([exact[t][:12] for t in times])
    want_f = np.array([exact[t][12:24] for t in times])
    np.testing.assert_allclose(solution.states("leader", times), want_l, rtol=0, atol=1e-8)
    np.testing.assert_allclose(solution.states("follower1", times), want_f, rtol=0, atol=1e-8)
    assert np.ptp(want_f[:, 2]) > 0.1  # the flight moves


def test_nonlinear_reference_departs_from_the_linear_one_at_second_order(linear_fmu, write):
    # the loop is linear in the scaled inputs; eq. (1) departs from eq. (2) by O(scale^2)
    times = np.linspace(0.0, STOP, 41)
    gaps, sizes = [], []
    for factor in (1.0, 0.1):
        loaded = load_scenario(write(scaled(scenario(linear_fmu), factor)))
        lin = ContinuousLoop(loaded, plant="linear").solve().states("follower1", times)
        non = ContinuousLoop(loaded, plant="nonlinear").solve().states("follower1", times)
        gaps.append(np.max(np.abs(lin - non)))
        sizes.append(np.max(np.abs(lin)))
    assert sizes[1] / sizes[0] == pytest.approx(0.1, rel=1e-6)
    assert 1e-4 < gaps[0] < 0.05 * sizes[0]
    assert 0.005 < gaps[1] / gaps[0] < 0.02


def test_source_times_of_table1_relay_after_the_link_loss():
    links = [LinkTimes("L", "f1", 1.0, ((35.0, 101.0),)), LinkTimes("L", "f2", 1.0),
             LinkTimes("f1", "f2", 2.0), LinkTimes("f2", "f1", 2.0)]
    sigma = source_times(links, origin="L", nodes=["L", "f1", "f2"], t0=0.0, t_end=100.0,
                         relay=True)["f1"]
    # the last direct sample (taken at 34 s) is held until the relayed one (3 s old) is newer
    assert [sigma(t) for t in (10.0, 34.99, 35.0, 36.5, 37.0, 50.0)] == pytest.approx(
        [9.0, 33.99, 34.0, 34.0, 34.0, 47.0])
    alone = source_times(links, origin="L", nodes=["L", "f1", "f2"], t0=0.0, t_end=100.0,
                         relay=False)["f1"]
    assert alone(80.0) == pytest.approx(34.0) and sigma(0.5) < -1e29


@pytest.mark.parametrize(("change", "key"), [
    (lambda d: d["links"][0].__setitem__("loss", 0.1), "links[0].loss"),
    (lambda d: d["links"][0].__setitem__("rate", 50.0), "links[0].rate"),
    (lambda d: d["vehicles"][1].__setitem__("parameters", {"Ix": 0.1}), "vehicles[1].parameters"),
    (lambda d: d.__setitem__("design", {"compensation": "velocity"}), "design.compensation"),
])
def test_what_has_no_continuous_counterpart_is_refused_by_key(change, key, linear_fmu,
                                                              write):
    data = scenario(linear_fmu)
    change(data)
    with pytest.raises(ScenarioError, match="  " + re.escape(key)):
        ContinuousLoop(load_scenario(write(data)), plant="linear")
