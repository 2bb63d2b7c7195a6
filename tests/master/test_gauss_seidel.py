"""Jacobi and Gauss-Seidel stepping against closed-form discrete solutions."""

import cmath
import math

import numpy as np
import pytest
from mock_blocks import Constant, Failing, Gain, Integrator

from cosim_formation.errors import DiagramError
from cosim_formation.master import BlockFailedError, Diagram, Master, simulate
from cosim_formation.master.block import Block, EndRun, Port

H, N = 0.05, 60
ALPHA, BETA = -0.8, 1.5      # block A: x' = ALPHA x + BETA u, exact for u held over a step
GAMMA = -2.0                 # block B: z' = GAMMA v, with v = A's output


class FirstOrder(Block):
    """x' = alpha x + beta u, stepped exactly for u held over the step; y = x."""

    def __init__(self, name, *, alpha, beta, x0):
        super().__init__(name, inputs=[Port("u", ())], outputs=[Port("y", ())])
        self.alpha, self.beta, self.x0, self.x = alpha, beta, x0, x0

    def initialize(self, t0):
        self.x = self.x0

    def output(self, t):
        self.y["y"][...] = self.x

    def update(self, t, h):
        a = math.exp(self.alpha * h)
        self.x = a * self.x + self.beta * (a - 1.0) / self.alpha * float(self.u["u"])


def power(m, k):
    """M^k of a real 2x2 matrix with distinct eigenvalues, in closed form (Sylvester)."""
    tr, det = np.trace(m), m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    root = cmath.sqrt(tr * tr - 4.0 * det)
    lp, lm = (tr + root) / 2.0, (tr - root) / 2.0
    eye = np.eye(2)
    return ((lp**k * (m - lm * eye) - lm**k * (m - lp * eye)) / (lp - lm)).real




def two_block_loop(order):
    """A -> gain -> B -> A; the gain (feedthrough) is stepped right after A."""
    a = FirstOrder("A", alpha=ALPHA, beta=BETA, x0=1.0)
    b = Integrator("B", x0=0.5)
    g = Gain("g", GAMMA, unit_in="1", unit_out="1")
    by_name = {"A": [a, g], "B": [b]}
    d = Diagram().add(*(blk for name in order for blk in by_name[name]))
    d.connect("A.y", "g.u").connect("g.y", "B.u").connect("B.y", "A.u")
    return d


def closed_form(kind):
    """[x_k, z_k] for k = 0..N: v_{k+1} = M v_k, v_k = M^k v_0."""
    a = math.exp(ALPHA * H)
    b = BETA * (a - 1.0) / ALPHA
    c = H * GAMMA
    m = {
        # both read t_k values
        "jacobi": np.array([[a, b], [c, 1.0]]),
        # A first: z_{k+1} = z_k + c x_{k+1} = z_k + c (a x_k + b z_k)
        "AB": np.array([[a, b], [c * a, 1.0 + c * b]]),
        # B first: x_{k+1} = a x_k + b z_{k+1} = a x_k + b (z_k + c x_k)
        "BA": np.array([[a + b * c, b], [c, 1.0]]),
    }[kind]
    v0 = np.array([1.0, 0.5])
    return np.array([power(m, k) @ v0 for k in range(N + 1)])


def states(result):
    return np.column_stack([result["A.y"], result["B.y"]])


@pytest.mark.parametrize("order", [("A", "B"), ("B", "A")])
def test_jacobi_two_block_loop_is_the_closed_form_in_any_order(order):
    res = simulate(two_block_loop(order), step=H, stop_time=N * H)
    np.testing.assert_allclose(states(res), closed_form("jacobi"), rtol=0, atol=1e-12)


@pytest.mark.parametrize("order", [("A", "B"), ("B", "A")])
def test_gauss_seidel_two_block_loop_is_the_closed_form_of_its_order(order):
    res = simulate(two_block_loop(order), step=H, stop_time=N * H, algorithm="gauss-seidel")
    expected = closed_form("".join(order))
    np.testing.assert_allclose(states(res), expected, rtol=0, atol=1e-12)
    # and it is not Jacobi's answer: the later block saw the earlier one at t_{k+1}
    assert np.max(np.abs(expected - closed_form("jacobi"))) > 1e-2


def test_gauss_seidel_equals_jacobi_when_each_reader_is_stepped_before_its_source():
    # i2 reads i1; stepped before it, i2 sees i1 at t_k as under Jacobi
    def diagram(order):
        blocks = {"c": Constant("c", 1.5), "i1": Integrator("i1"), "i2": Integrator("i2")}
        d = Diagram().add(*(blocks[n] for n in order))
        return d.connect("c.y", "i1.u").connect("i1.y", "i2.u")

    jac = simulate(diagram(["c", "i1", "i2"]), step=H, stop_time=N * H)
    late = simulate(diagram(["c", "i2", "i1"]), step=H, stop_time=N * H,
                    algorithm="gauss-seidel")
    for name in ("i1.y", "i2.y"):
        np.testing.assert_array_equal(late[name], jac[name])
    early = simulate(diagram(["c", "i1", "i2"]), step=H, stop_time=N * H,
                     algorithm="gauss-seidel")
    k = np.arange(N + 1)
    # i2_{k+1} = i2_k + h i1_{k+1}: sum of c h^2 j for j = 1..k
    np.testing.assert_allclose(early["i2.y"], 1.5 * H**2 * k * (k + 1) / 2, rtol=1e-12,
                               atol=1e-15)


def test_gauss_seidel_order_must_respect_every_feedthrough():
    a = FirstOrder("A", alpha=ALPHA, beta=BETA, x0=1.0)
    b = Integrator("B")
    g = Gain("g", GAMMA, unit_in="1", unit_out="1")
    d = Diagram().add(g, a, b)  # g reads A.y through feedthrough but comes first
    d.connect("A.y", "g.u").connect("g.y", "B.u").connect("B.y", "A.u")
    with pytest.raises(DiagramError, match=r"block 'g' reads A\.y through its feedthrough "
                                           r"input g\.u but is stepped before 'A'"):
        Master(d, step=H, algorithm="gauss-seidel")
    Master(d, step=H)  # Jacobi orders the outputs itself: accepted


def test_unknown_algorithm_is_refused():
    d = Diagram().add(Constant("c", 1.0))
    with pytest.raises(DiagramError, match="algorithm 'newton'"):
        Master(d, step=H, algorithm="newton")


def test_gauss_seidel_multirate_block_holds_and_steps_over_its_period():
    # i2 (period 2) reads i1 (period 1) stepped before it: it sees i1 at t_{k+1} at even k
    d = Diagram().add(Constant("c", 1.0), Integrator("i1"), Integrator("i2", period=2))
    d.connect("c.y", "i1.u").connect("i1.y", "i2.u")
    res = simulate(d, step=H, stop_time=10 * H, algorithm="gauss-seidel")
    i1 = np.arange(11) * H
    expected = [0.0]
    x = 0.0
    for k in range(10):
        if k % 2 == 0:
            x += 2 * H * i1[k + 1]
        expected.append(x if (k + 1) % 2 == 0 else expected[-1])
    np.testing.assert_allclose(res["i2.y"], expected, rtol=1e-12, atol=1e-15)


def test_gauss_seidel_failure_names_the_block_phase_and_time():
    good = Integrator("good")
    bad = Failing("bad", fail_step=5)
    d = Diagram().add(Constant("one", 1.0), good, bad)
    d.connect("one.y", "good.u").connect("one.y", "bad.u")
    with pytest.raises(BlockFailedError) as exc:
        simulate(d, step=0.01, stop_time=1.0, algorithm="gauss-seidel")
    err = exc.value
    assert err.block == "bad" and err.phase == "update" and err.step == 5
    assert len(err.result) == 6 and good.terminated == bad.terminated == 1


class Stopper(Integrator):
    """An integrator that asks to end the run in its update at step 3."""

    def update(self, t, h):
        if t >= 3 * h - 1e-12:
            raise EndRun(f"stopper at t = {t:g} s", time=t)
        super().update(t, h)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_block_ends_the_run_alike_under_both_algorithms(algorithm):
    d = Diagram().add(Constant("one", 1.0), Integrator("before"), Stopper("stop"))
    d.connect("one.y", "before.u").connect("before.y", "stop.u")
    res = simulate(d, step=0.5, stop_time=10.0, algorithm=algorithm)
    assert res.complete and res.end_time == 1.5 and res.ended == "stopper at t = 1.5 s"
    np.testing.assert_allclose(res["before.y"], [0.0, 0.5, 1.0, 1.5])
