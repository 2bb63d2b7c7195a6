"""Our plant FMUs in the master: agreement with fmpy.simulate_fmu, failure, interface."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

from cosim_formation.errors import PlantInterfaceError
from cosim_formation.fmu import PlantBlock, check_plant_interface
from cosim_formation.fmu.plant import OUTPUTS
from cosim_formation.master import Block, BlockFailedError, Diagram, Port, Recorder, simulate

H = 0.01
HOLD = 0.1   # the command changes every 10 steps
U_TABLE = np.array([[0.3, 0.0, 0.02, -0.01], [-0.2, 0.05, -0.03, 0.02],
                    [0.1, -0.05, 0.01, 0.03], [0.0, 0.0, 0.0, 0.0]])
START = {"m": 0.64, "x0": 1.0, "y0": -2.0, "z0": 0.5}


class Table(Block):
    """U(t) piecewise constant: row j of U_TABLE on [j*HOLD, (j+1)*HOLD), else NaN from t_nan."""

    def __init__(self, *, t_nan=None):
        super().__init__("cmd", outputs=[Port("U", (4,), ("N", "rad/s2", "rad/s2", "rad/s2"))])
        self.t_nan = t_nan

    def output(self, t):
        j = min(int(np.floor(t / HOLD + 1e-9)), len(U_TABLE) - 1)
        self.y["U"][...] = U_TABLE[j]
        if self.t_nan is not None and t >= self.t_nan - 1e-12:
            self.y["U"][0] = np.nan


def _fmpy_input():
    rows = []
    for j, u in enumerate(U_TABLE):
        rows.append((j * HOLD, *u))
        rows.append(((j + 1) * HOLD, *u))
    return np.array(rows, dtype=[("time", float)] + [(f"u{i}", float) for i in range(1, 5)])


@pytest.mark.parametrize("model", ["Nonlinear", "LinearHover"])
def test_master_agrees_with_fmpy_simulate_fmu(plant_fmus, model):
    stop = len(U_TABLE) * HOLD
    d = Diagram().add(Table(), PlantBlock("p", plant_fmus[model], vector=True, start=START))
    d.connect("cmd.U", "p.U")
    ours = simulate(d, step=H, stop_time=stop, recorder=Recorder(["p.X"]))
    ref = simulate_fmu(str(plant_fmus[model]), start_time=0.0, stop_time=stop, step_size=H,
                       output_interval=H, start_values=START, input=_fmpy_input(),
                       output=list(OUTPUTS))
    assert ref.shape[0] == len(ours)
    np.testing.assert_allclose(ours.time, ref["time"], rtol=0, atol=1e-12)
    expected = np.column_stack([ref[name] for name in OUTPUTS])
    np.testing.assert_allclose(ours["p.X"], expected, rtol=0, atol=1e-12)
    assert np.ptp(expected[:, OUTPUTS_INDEX["z"]]) > 1e-3   # the command moved the plant


OUTPUTS_INDEX = {name: i for i, name in enumerate(OUTPUTS)}


def test_nan_command_stops_the_run_and_frees_every_instance(plant_fmus, monkeypatch):
    freed = []
    free = FMU2Slave.freeInstance
    monkeypatch.setattr(FMU2Slave, "freeInstance", lambda self: (freed.append(
        self.instanceName), free(self))[1])
    t_nan = 0.37
    d = Diagram().add(Table(t_nan=t_nan),
                      PlantBlock("leader", plant_fmus["Nonlinear"], vector=True),
                      PlantBlock("follower", plant_fmus["Nonlinear"], vector=True))
    d.connect("cmd.U", "leader.U").connect("cmd.U", "follower.U")
    with pytest.raises(BlockFailedError) as exc:
        simulate(d, step=H, stop_time=1.0)
    err = exc.value
    assert err.block in ("leader", "follower") and err.phase == "update"
    assert "fmi2DoStep" in str(err) and "t = 0.37 s" in str(err)
    assert len(err.result) == 38 and err.result.time[-1] == pytest.approx(t_nan)
    assert np.isfinite(err.result["leader.X"]).all()
    assert sorted(freed) == ["follower", "leader"]


def test_plant_interface_accepts_ours_and_names_what_is_missing(plant_fmus, mock_fmus):
    for path in plant_fmus.values():
        assert check_plant_interface(read_model_description(str(path)), where=path.name)
    with pytest.raises(PlantInterfaceError) as exc:
        PlantBlock("p", mock_fmus[2])
    msg = str(exc.value)
    assert "missing input 'u1'" in msg and "missing output 'dphi'" in msg
    assert "missing parameter 'g'" in msg and "It offers inputs ['u']" in msg


def test_scalar_plant_ports_carry_the_si_units(plant_fmus):
    p = PlantBlock("p", plant_fmus["Nonlinear"], wind=True)
    assert list(p.outputs) == list(OUTPUTS)
    assert p.inputs["u1"].unit == "N" and p.inputs["wind_x"].unit == "m/s"
    assert p.outputs["theta"].unit == "rad" and p.outputs["dtheta"].unit == "rad/s"
    assert p.feedthrough == frozenset()
