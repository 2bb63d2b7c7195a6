"""FMUs in the compiled step loop: failures and early ends as in the master's plain loop.

The test blocks offer their own kernels (:meth:`Block.kernels`), so these diagrams run in
the loop; the same diagrams in the plain loop are the reference.
"""

from __future__ import annotations

import numpy as np
import pytest

from cosim_formation.blocks.sources import CommandGenerator, TimeFunction
from cosim_formation.blocks.sources import Ramp as RampTerm
from cosim_formation.errors import BlockParameterError
from cosim_formation.fmu import FMUBlock
from cosim_formation.loop.kernels import LinearKernel, core_kernel
from cosim_formation.master import Block, BlockFailedError, Diagram, Master, Port
from cosim_formation.master.block import EndRun
from cosim_formation.policy import ENV as POLICY_ENV


def engine(monkeypatch, mode: str) -> None:
    """``"on"``: the compiled loop (the default engine); ``"off"``: the plain loop."""
    monkeypatch.setenv(POLICY_ENV["engine"], "compiled" if mode == "on" else "plain")


class Ramp(Block):
    def __init__(self, name: str, slope: float):
        super().__init__(name, outputs=[Port("y", (), "m/s")])
        self.slope = slope

    def output(self, t):
        self.y["y"][...] = self.slope * t

    def kernels(self, slots, *, step):
        """The source core of a command with this ramp on x, its r[1] into y."""
        axes = [TimeFunction((RampTerm(self.slope),)), TimeFunction(), TimeFunction()]
        form = CommandGenerator("c", axes=axes).core_form(step=step)
        kernel = core_kernel(self.name, form.spec, form.parameters, inputs=[], outputs=[],
                             slots=slots)
        kernel.out_buf, kernel.out_vr = slots("y"), [form.spec.by_name()["r[1]"].reference]
        return [kernel]


class Relabel(Block):
    """y = 2 u: carries an FMU's x (m) into the next one's u (m/s)."""

    def __init__(self, name: str):
        super().__init__(name, inputs=[Port("u", (), "m")], outputs=[Port("y", (), "m/s")],
                         feedthrough=["u"])

    def output(self, t):
        self.y["y"][...] = 2.0 * self.u["u"]

    def kernels(self, slots, *, step):
        return [LinearKernel(y_dst=slots("y"), y_rows=[[(2.0, slots("u")[0])]])]


def chain(fmu, n: int, start: dict | None = None) -> Diagram:
    d = Diagram().add(Ramp("src", 1.5))
    source = "src.y"
    for i in range(n):
        d.add(FMUBlock(f"m{i}", fmu, outputs=["x"], start=(start or {}).get(i)),
              Relabel(f"r{i}"))
        d.connect(source, f"m{i}.u").connect(f"m{i}.x", f"r{i}.u")
        source = f"r{i}.y"
    return d


def fly(make, monkeypatch, mode: str, stop: float = 1.0):
    engine(monkeypatch, mode)
    master = Master(make(), step=0.05, check_finite=True)
    try:
        return master.run(stop), master, None
    except BlockFailedError as exc:
        return exc.result, master, exc


def test_a_chain_of_fmus_flies_the_same_bits(mock_fmus, monkeypatch) -> None:
    start = {0: {"x0": 0.25}, 2: {"x0": -1.0}}
    fast, master, _ = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "on")
    assert master.compiled
    plain, master, _ = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "off")
    assert not master.compiled
    assert fast.values.tobytes() == plain.values.tobytes()
    t = plain.time  # the closed form of the first FMU: sums of the held ramp
    np.testing.assert_allclose(fast["m0.x"], 0.25 + 1.5 * 0.05 * 0.05 * (
        np.arange(len(t)) * (np.arange(len(t)) - 1) / 2), rtol=1e-12)


@pytest.mark.parametrize("start", [{1: {"fail_time": 0.35}}, {2: {"discard_time": 0.2}},
                                   {0: {"fail_time": 0.0}}])
def test_a_failing_fmu_stops_the_run_as_in_the_plain_loop(mock_fmus, monkeypatch, start):
    fast, master, fast_exc = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "on")
    assert master.compiled
    plain, _, plain_exc = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "off")
    assert fast_exc is not None and plain_exc is not None
    assert str(fast_exc) == str(plain_exc)
    assert (fast_exc.block, fast_exc.phase, fast_exc.step, fast_exc.time) == \
        (plain_exc.block, plain_exc.phase, plain_exc.step, plain_exc.time)
    assert fast_exc.block == f"m{next(iter(start))}"
    assert fast.values.tobytes() == plain.values.tobytes()


class Plain(Relabel):
    """A block with no kernel: called from Python; fails or ends the run when asked."""

    def kernels(self, slots, *, step):
        return None

    def __init__(self, name: str, *, fail_at: float = 1e300, end_at: float = 1e300):
        super().__init__(name)
        self.fail_at, self.end_at = fail_at, end_at
        self.seen = 0.0

    def output(self, t):
        if t >= self.fail_at - 1e-9:
            raise BlockParameterError(f"block {self.name!r}: asked to fail at t = {t:g} s")
        self.y["y"][...] = 2.0 * self.u["u"] + self.seen

    def update(self, t, h):
        if t >= self.end_at - 1e-9:
            raise EndRun(f"block {self.name!r} ended the run at t = {t:g} s", time=t)
        self.seen += h * float(self.u["u"])


def hybrid(fmu, **plain) -> Diagram:
    """ramp -> m0 -> p (Python, stateful) -> m1 -> r1: the loop hands p's calls to Python."""
    d = Diagram().add(Ramp("src", 1.5), FMUBlock("m0", fmu, outputs=["x"]), Plain("p", **plain),
                      FMUBlock("m1", fmu, outputs=["x"]), Relabel("r1"))
    return d.connect("src.y", "m0.u").connect("m0.x", "p.u").connect("p.y", "m1.u") \
        .connect("m1.x", "r1.u")


@pytest.mark.parametrize("plain", [{}, {"fail_at": 0.4}, {"end_at": 0.6}])
def test_a_block_without_a_kernel_runs_in_python_in_its_place(mock_fmus, monkeypatch, plain):
    fast, master, fast_exc = fly(lambda: hybrid(mock_fmus[2], **plain), monkeypatch, "on")
    assert master.compiled
    reference, _, plain_exc = fly(lambda: hybrid(mock_fmus[2], **plain), monkeypatch, "off")
    assert fast.values.tobytes() == reference.values.tobytes()
    assert (fast.ended, fast.end_time) == (reference.ended, reference.end_time)
    assert str(fast_exc) == str(plain_exc)
    if plain_exc is not None:
        assert (fast_exc.block, fast_exc.phase, fast_exc.step) == ("p", "output", 8)
    if "end_at" in plain:
        assert fast.complete and "ended the run at t = 0.6 s" in fast.ended


def test_a_diagram_mostly_without_kernels_keeps_the_plain_loop(mock_fmus, monkeypatch):
    def make():
        d = chain(mock_fmus[2], 1)
        for i in range(4):
            d.add(Plain(f"p{i}")).connect("m0.x", f"p{i}.u")
        return d

    fast, master, _ = fly(make, monkeypatch, "on")
    assert not master.compiled
    plain, _, _ = fly(make, monkeypatch, "off")
    assert fast.values.tobytes() == plain.values.tobytes()


@pytest.mark.parametrize("name", ["Types2", "Types3"])
def test_an_fmu_that_ends_the_run_ends_it_at_the_same_step(c_fmus, monkeypatch, name):
    def make():
        d = Diagram().add(Ramp("src", 1.0),
                          FMUBlock("f", c_fmus[name], inputs=["u"], outputs=["x"],
                                   start={"stop_at": 0.55}))
        return d.connect("src.y", "f.u")

    results = {}
    for mode in ("on", "off"):
        engine(monkeypatch, mode)
        master = Master(make(), step=0.1)
        results[mode] = master.run(1.0), master.compiled
    (fast, compiled), (plain, _) = results["on"], results["off"]
    assert compiled
    assert fast.complete and fast.ended == plain.ended
    # Types2 refuses the step that would pass stop_at (its last successful time is 0.5 s);
    # Types3 completes it, then asks to end: that step's row is recorded
    end = 0.5 if name == "Types2" else 0.6
    words = "asked to end the simulation at t = 0.5 s" if name == "Types2" else \
        "ended the simulation at t = 0.6 s, at the end of its step from t = 0.5 s"
    assert words in fast.ended
    assert fast.end_time == plain.end_time == pytest.approx(end) == fast.time[-1]
    assert fast.values.tobytes() == plain.values.tobytes()


def test_an_fmu_with_typed_ports_is_called_from_python(c_fmus, monkeypatch) -> None:
    from cosim_formation.master import Recorder

    def make():
        d = Diagram().add(Ramp("src", 1.0), FMUBlock("f", c_fmus["Types2"], inputs=["u"]),
                          Relabel("r0"), Relabel("r1"))
        return d.connect("src.y", "f.u").connect("f.x", "r0.u").connect("f.x", "r1.u")

    results = {}
    for mode in ("on", "off"):
        engine(monkeypatch, mode)
        master = Master(make(), step=0.1, recorder=Recorder(["f.x", "r0.y", "r1.y"]))
        results[mode] = master.run(1.0), master.compiled, master.typed
    (fast, compiled, typed), (plain, _, _) = results["on"], results["off"]
    assert compiled and typed  # typed ports in the diagram, float ones recorded
    assert fast.values.tobytes() == plain.values.tobytes() and len(fast) == 11
