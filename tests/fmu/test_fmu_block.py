"""An FMU as a block, tested on a tiny FMI 2.0 FMU built from tests/fmu/mock."""

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from cosim_formation.errors import FMUError, SimulationError
from cosim_formation.fmu import FMUBlock
from cosim_formation.master import Block, BlockFailedError, Diagram, Master, Port, simulate


class Const(Block):
    def __init__(self, name, value, unit="m/s"):
        super().__init__(name, outputs=[Port("y", (), unit)])
        self.value = value

    def output(self, t):
        self.y["y"][...] = self.value


@pytest.fixture
def spy(monkeypatch):
    calls = {"free": 0, "terminate": 0}
    free, term = FMU2Slave.freeInstance, FMU2Slave.terminate

    def spy_free(self):
        calls["free"] += 1
        return free(self)

    def spy_terminate(self):
        calls["terminate"] += 1
        return term(self)

    monkeypatch.setattr(FMU2Slave, "freeInstance", spy_free)
    monkeypatch.setattr(FMU2Slave, "terminate", spy_terminate)
    return calls


def test_ports_units_and_feedthrough_come_from_the_model_description(mock_fmus):
    b = FMUBlock("m", mock_fmus[2])
    assert list(b.inputs) == ["u"] and b.inputs["u"].unit == "m/s"
    assert list(b.outputs) == ["x", "y", "steps"] and b.outputs["x"].unit == "m"
    assert b.outputs["steps"].dtype == "int32"          # every type is a port
    assert b.feedthrough == {"u"}        # y = k*u depends on u
    g = FMUBlock("g", mock_fmus[2], outputs={"xy": ["x", "y"]})
    assert g.outputs["xy"].shape == (2,) and g.outputs["xy"].unit == ("m", "m/s")


def test_integrates_and_feeds_through_with_start_values(mock_fmus, spy):
    h, n = 0.1, 20
    plant = FMUBlock("m", mock_fmus[2], start={"k": 3.0, "x0": 0.5, "tag": "a", "on": False})
    d = Diagram().add(Const("c", 1.5), plant).connect("c.y", "m.u")
    res = simulate(d, step=h, stop_time=n * h)
    t = np.arange(n + 1) * h
    np.testing.assert_allclose(res["m.x"], 0.5 + 1.5 * t, rtol=1e-13)
    np.testing.assert_allclose(res["m.y"], 4.5 * np.ones(n + 1), rtol=1e-15)
    assert spy == {"free": 1, "terminate": 1}


def test_two_fmus_step_together(mock_fmus):
    # m2 integrates m1.x held over each step (Jacobi)
    h, n = 0.1, 10
    m1 = FMUBlock("m1", mock_fmus[2], outputs=["x"])
    m2 = FMUBlock("m2", mock_fmus[2], outputs=["x"])
    # m1.x is in m, m2.u in m/s: a relabelling block carries the value across
    d2 = Diagram().add(Const("c", 1.0), m1, m2, Relabel()).connect("c.y", "m1.u")
    d2.connect("m1.x", "r.u").connect("r.y", "m2.u")
    res = simulate(d2, step=h, stop_time=n * h)
    k = np.arange(n + 1)
    np.testing.assert_allclose(res["m2.x"], h**2 * k * (k - 1) / 2, rtol=1e-12, atol=1e-15)


class Relabel(Block):
    def __init__(self):
        super().__init__("r", inputs=[Port("u", (), "m")], outputs=[Port("y", (), "m/s")],
                         feedthrough=["u"])

    def output(self, t):
        self.y["y"][...] = self.u["u"]


def test_do_step_error_names_block_function_time_and_frees(mock_fmus, spy):
    plant = FMUBlock("plant", mock_fmus[2], start={"fail_time": 0.35})
    d = Diagram().add(Const("c", 2.0), plant).connect("c.y", "plant.u")
    with pytest.raises(BlockFailedError) as exc:
        simulate(d, step=0.05, stop_time=1.0)
    msg = str(exc.value)
    assert "block 'plant'" in msg and "fmi2DoStep" in msg and "status 3 (error)" in msg
    assert "t = 0.35 s" in msg
    res = exc.value.result
    np.testing.assert_allclose(res.time, np.arange(8) * 0.05, rtol=1e-15)
    np.testing.assert_allclose(res["plant.x"], 2.0 * res.time, rtol=1e-13)
    assert spy == {"free": 1, "terminate": 0}     # no terminate after an error status


def test_discard_is_an_error_with_the_last_successful_time(mock_fmus, spy):
    plant = FMUBlock("plant", mock_fmus[2], start={"discard_time": 0.2})
    d = Diagram().add(Const("c", 1.0), plant).connect("c.y", "plant.u")
    with pytest.raises(SimulationError, match=r"status 2 \(discard\).*last successful time 0.2"):
        simulate(d, step=0.1, stop_time=1.0)
    assert spy == {"free": 1, "terminate": 1}


def test_every_instance_is_freed_when_another_block_fails(mock_fmus, spy):
    class Boom(Block):
        def __init__(self):
            super().__init__("boom", inputs=[Port("u", (), "m")], feedthrough=["u"])

        def output(self, t):
            if t > 0.25:
                raise SimulationError("boom")

    a, b = FMUBlock("a", mock_fmus[2]), FMUBlock("b", mock_fmus[2])
    d = Diagram().add(Const("c", 1.0), a, b, Boom())
    d.connect("c.y", "a.u").connect("c.y", "b.u").connect("a.x", "boom.u")
    with pytest.raises(BlockFailedError, match="block 'boom' failed in output"):
        simulate(d, step=0.1, stop_time=1.0)
    assert spy == {"free": 2, "terminate": 2}


def test_state_snapshot_restores_the_fmu(mock_fmus):
    plant = FMUBlock("m", mock_fmus[2], outputs=["x"])
    d = Diagram().add(Const("c", 1.0), plant).connect("c.y", "m.u")
    master = Master(d, step=0.1)
    plant.bind({"u": master.buffer[:1].reshape(())}, {"x": master.buffer[1:2].reshape(())})
    master.buffer[0] = 1.0
    plant.start(0.0)
    try:
        plant.update(0.0, 0.1)
        snap = plant.get_state()
        plant.update(0.1, 0.1)
        plant.output(0.2)
        assert float(plant.y["x"]) == pytest.approx(0.2)
        plant.set_state(snap)
        plant.output(0.1)
        assert float(plant.y["x"]) == pytest.approx(0.1)
        plant.reset()
        plant.output(0.0)
        assert float(plant.y["x"]) == 0.0
    finally:
        plant.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"inputs": ["nope"]}, r"no input 'nope' \(input variables: \['u'\]\)"),
        ({"outputs": {"mixed": ["x", "steps"]}}, "groups variables of types"),
        ({"start": {"zzz": 1}}, "no variable 'zzz' to set"),
        ({"start": {"x": 1.0}}, "cannot be given a start value"),
        ({"start": {"on": "maybe"}}, "not a valid Boolean"),
    ],
)
def test_bad_names_and_values_are_refused(mock_fmus, kwargs, match):
    with pytest.raises(FMUError, match=match):
        FMUBlock("m", mock_fmus[2], **kwargs)


def test_missing_and_non_fmu_files(tmp_path):
    with pytest.raises(FMUError, match="no FMU file"):
        FMUBlock("m", tmp_path / "none.fmu")
    bad = tmp_path / "bad.fmu"
    bad.write_text("not a zip")
    with pytest.raises(FMUError, match="cannot read the model description"):
        FMUBlock("m", bad)
