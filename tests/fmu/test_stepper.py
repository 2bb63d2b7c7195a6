"""The C stepping helper gives the plain path's results and errors, call for call."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from cosim_formation.fmu import FMUBlock, stepper
from cosim_formation.master import Block, BlockFailedError, Diagram, Master, Port, Recorder
from cosim_formation.scenario.builder import build
from cosim_formation.scenario.loader import scenario_from_data

TABLE1 = Path(__file__).resolve().parents[2] / "scenarios" / "paper-table1.toml"


class Ramp(Block):
    def __init__(self, name: str, slope: float):
        super().__init__(name, outputs=[Port("y", (), "m/s")])
        self.slope = slope

    def output(self, t):
        self.y["y"][...] = self.slope * t


class Relabel(Block):
    """y = 2 u: carries an FMU's x (m) into the next one's u (m/s)."""

    def __init__(self, name: str):
        super().__init__(name, inputs=[Port("u", (), "m")], outputs=[Port("y", (), "m/s")],
                         feedthrough=["u"])

    def output(self, t):
        self.y["y"][...] = 2.0 * self.u["u"]


def chain(fmu, n: int, start: dict | None = None) -> Diagram:
    """ramp -> m0 -> r0 -> m1 -> ... : each FMU integrates the previous one's x."""
    d = Diagram().add(Ramp("src", 1.5))
    source = "src.y"
    for i in range(n):
        d.add(FMUBlock(f"m{i}", fmu, outputs=["x"], start=(start or {}).get(i)),
              Relabel(f"r{i}"))
        d.connect(source, f"m{i}.u").connect(f"m{i}.x", f"r{i}.u")
        source = f"r{i}.y"
    return d


def fly(make, monkeypatch, mode: str, stop: float = 1.0):
    monkeypatch.setenv(stepper.ENV, mode)
    master = Master(make(), step=0.05)
    try:
        return master.run(stop), master, None
    except BlockFailedError as exc:
        return exc.result, master, exc


def test_the_helper_compiles_and_groups_the_fmus(mock_fmus, monkeypatch) -> None:
    assert stepper.library() is not None
    _, master, _ = fly(lambda: chain(mock_fmus[2], 3), monkeypatch, "on")
    assert isinstance(master._out_owner[0][0], stepper.Group)
    assert [b.name for b in master._out_owner[0][0].blocks] == ["m0", "m1", "m2"]
    _, plain, _ = fly(lambda: chain(mock_fmus[2], 3), monkeypatch, "off")
    assert not any(isinstance(b, stepper.Group) for b in plain._out_owner[0])


def test_grouped_run_equals_plain_run(mock_fmus, monkeypatch) -> None:
    start = {0: {"x0": 0.25}, 2: {"x0": -1.0}}
    fast, _, _ = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "on")
    plain, _, _ = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "off")
    assert fast.columns == plain.columns
    assert fast.values.tobytes() == plain.values.tobytes()
    # and both are the closed form: m0.x = 0.25 + 0.75 t_k-sums of the held ramp
    t = plain.time
    np.testing.assert_allclose(plain["m0.x"], 0.25 + 1.5 * 0.05 * 0.05 * (
        np.arange(len(t)) * (np.arange(len(t)) - 1) / 2), rtol=1e-12)


@pytest.mark.parametrize("start", [{1: {"fail_time": 0.35}}, {2: {"discard_time": 0.2}}])
def test_a_failing_fmu_stops_the_run_like_the_plain_path(mock_fmus, monkeypatch, start):
    fast, _, fast_exc = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "on")
    plain, _, plain_exc = fly(lambda: chain(mock_fmus[2], 3, start), monkeypatch, "off")
    assert fast_exc is not None and plain_exc is not None
    assert str(fast_exc) == str(plain_exc)
    assert (fast_exc.block, fast_exc.phase, fast_exc.step) == \
        (plain_exc.block, plain_exc.phase, plain_exc.step)
    assert fast_exc.block == f"m{next(iter(start))}"
    assert fast.values.tobytes() == plain.values.tobytes()


def test_fmus_with_feedthrough_keep_the_plain_path(mock_fmus, monkeypatch) -> None:
    def make():
        d = Diagram().add(Ramp("src", 1.0))
        for i in range(2):  # both outputs: y = k u feeds through
            d.add(FMUBlock(f"m{i}", mock_fmus[2]))
            d.connect("src.y", f"m{i}.u")
        return d

    fast, master, _ = fly(make, monkeypatch, "on")
    plain, _, _ = fly(make, monkeypatch, "off")
    assert not any(isinstance(b, stepper.Group) for b in master._out_owner[0])
    assert fast.values.tobytes() == plain.values.tobytes()


def test_a_formation_flies_the_same_with_and_without_the_helper(plant_fmus, monkeypatch):
    data = tomllib.loads(TABLE1.read_text(encoding="utf-8"))
    data["simulation"]["stop_time"] = 40.0  # the link loss at 35 s and the switch at 30 s
    loaded = scenario_from_data(data, path=TABLE1, source="table1",
                                fmu_dirs=[plant_fmus["LinearHover"].parent])
    results = {}
    monkeypatch.setenv("COSIM_FORMATION_LOOP", "off")  # the helper, not the compiled loop
    for mode in ("on", "off"):
        monkeypatch.setenv(stepper.ENV, mode)
        flight = build(loaded)
        master = Master(flight.diagram, step=0.01, recorder=Recorder(flight.recorded_ports),
                        check_finite=True)
        results[mode] = master.run(40.0)
        assert any(isinstance(b, stepper.Group) for b in master._out_owner[0]) == (mode == "on")
    assert results["on"].values.tobytes() == results["off"].values.tobytes()


def test_without_the_helper_the_plain_path_runs(mock_fmus, monkeypatch, tmp_path) -> None:
    from cosim_formation import cachedir, native

    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv(cachedir.ENV, str(blocked / "cache"))  # cannot be created
    monkeypatch.setattr(native, "_loaded", {})
    assert stepper.library() is None
    result, master, _ = fly(lambda: chain(mock_fmus[2], 3), monkeypatch, "on")
    assert not any(isinstance(b, stepper.Group) for b in master._out_owner[0])
    monkeypatch.setattr(native, "_loaded", {})
    monkeypatch.setenv(cachedir.ENV, str(tmp_path / "cache"))
    plain, _, _ = fly(lambda: chain(mock_fmus[2], 3), monkeypatch, "off")
    assert result.values.tobytes() == plain.values.tobytes()


def test_helpers_and_fmus_are_compiled_without_fused_multiply_add(tmp_path, monkeypatch):
    """Same bits on every machine: no FMA contraction in helpers (cache key too) or FMUs."""
    from cosim_formation import native
    from cosim_formation.export import package

    assert "-ffp-contract=off" in native.FLAGS and "-ffp-contract=off" in package._C_FLAGS
    seen: list[list[str]] = []
    monkeypatch.setattr(native.subprocess, "run",
                        lambda cmd, **kw: seen.append(cmd) or native.subprocess.CompletedProcess(
                            cmd, 1))
    assert native._compile(tmp_path / "x.c", tmp_path / "x.so") is False
    assert "-ffp-contract=off" in seen[0]
