"""An FMU that ends the simulation after completing its step: that step is recorded.

Faulty2 / Faulty3 (tests/fmu/models/faulty*.c) behave like the Modelica Reference FMUs'
Stair with ``stop_count = 10``: a counter from 1, up by 1 at every whole second, that ends
the simulation in the step that reaches t = 9 s (value 10). fmpy's own simulation of the
same FMU is the reference: its rows, the last at t = 9 s with value 10.
"""

import fmpy
import numpy as np
import pytest

from cosim_formation import cli
from cosim_formation.fmu import FMUBlock
from cosim_formation.master import Diagram, Master
from cosim_formation.policy import ExecutionPolicy

H = 0.2
STAIR = {"stop_count": 10}


def _fly(fmu, *, engine="compiled", algorithm="jacobi"):
    diagram = Diagram().add(FMUBlock("stair", fmu, inputs=[], outputs=["level", "x"],
                                     start=STAIR))
    master = Master(diagram, step=H, algorithm=algorithm,
                    policy=ExecutionPolicy(engine=engine))
    return master.run(10.0), master


@pytest.mark.parametrize("name", ["Faulty2", "Faulty3"])
@pytest.mark.parametrize(("engine", "algorithm"), [("compiled", "jacobi"), ("plain", "jacobi"),
                                                   ("plain", "gauss-seidel")])
def test_the_step_in_which_a_stair_ends_the_run_is_recorded(c_fmus, name, engine, algorithm):
    ref = fmpy.simulate_fmu(str(c_fmus[name]), stop_time=10.0, output_interval=H,
                            start_values=STAIR)
    assert ref["time"][-1] == pytest.approx(9.0) and ref["counter"][-1] == 10
    result, master = _fly(c_fmus[name], engine=engine, algorithm=algorithm)
    assert master.compiled == (engine == "compiled")
    assert result.complete and len(result) == len(ref) == 46
    np.testing.assert_allclose(result.time, ref["time"], rtol=1e-15, atol=1e-15)
    np.testing.assert_array_equal(result["stair.level"], ref["counter"])
    assert result["stair.level"][-1] == 10.0 and result.end_time == pytest.approx(9.0)
    assert result.ended == ("block 'stair': the FMU ended the simulation at t = 9 s, at the "
                            "end of its step from t = 8.8 s")


def test_the_other_blocks_complete_the_step_and_are_recorded(c_fmus):
    """A second FMU after the stair in the update order still steps to t = 9 s."""
    def make():
        d = Diagram().add(FMUBlock("stair", c_fmus["Faulty2"], inputs=[], outputs=["level"],
                                   start=STAIR),
                          FMUBlock("other", c_fmus["Faulty3"], inputs=[], outputs=["level"]))
        return d

    for engine in ("compiled", "plain"):
        master = Master(make(), step=H, policy=ExecutionPolicy(engine=engine))
        result = master.run(10.0)
        assert result.time[-1] == pytest.approx(9.0)
        assert result["other.level"][-1] == 10.0  # its step to 9 s was made too


def test_fmu_simulate_writes_the_last_step_and_says_who_ended_the_run(c_fmus, tmp_path,
                                                                     capsys):
    out = tmp_path / "stair.csv"
    assert cli.main(["fmu", "simulate", str(c_fmus["Faulty2"]), "--step", "0.2",
                     "--start", "stop_count=10", "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "time,x,level,counter" and lines[-1] == "9,0,10,10"
    assert "Faulty2.fmu: block 'Faulty2': the FMU ended the simulation at t = 9 s" in \
        capsys.readouterr().err
