"""--design from-plant on a Co-Simulation-only plant, through saved and restored states.

Tolerances: the matrices equal the Model Exchange route's (directional derivatives) to
1e-6 absolute (the measurement runs the FMU at rtol 1e-12 over steps of 1 ms, with
Richardson extrapolation); the gains designed on them agree to 1e-5 relative.
"""

import re
import zipfile

import numpy as np
import pytest

from cosim_formation import cli
from cosim_formation.control import design_follower, design_leader, linear_model_from_plant
from cosim_formation.errors import FMUError
from cosim_formation.fmu.linearize import linearize_plant


def cs_only(source, target, *, can_save=True):
    """A copy of a plant FMU without its ModelExchange element."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                text = re.sub(r"<ModelExchange .*?</ModelExchange>", "", data.decode(),
                              flags=re.S)
                assert "<ModelExchange" not in text
                if not can_save:
                    text = text.replace('canGetAndSetFMUstate="true"',
                                        'canGetAndSetFMUstate="false"')
                data = text.encode()
            zout.writestr(item, data)
    return target


@pytest.fixture(scope="module")
def nonlinear_cs(plant_fmus, tmp_path_factory):
    return cs_only(plant_fmus["Nonlinear"], tmp_path_factory.mktemp("cs") / "NonlinearCS.fmu")


@pytest.mark.parametrize("mass", [0.64, 2.0])
def test_cs_only_plant_linearises_as_the_model_exchange_route(plant_fmus, nonlinear_cs, mass):
    me = linearize_plant(plant_fmus["Nonlinear"], start={"m": mass}, method="directional")
    cs = linearize_plant(nonlinear_cs, start={"m": mass})
    assert cs.method == "cs-finite-differences" and cs.state_names == me.state_names
    np.testing.assert_allclose(cs.A, me.A, rtol=0, atol=1e-6)
    np.testing.assert_allclose(cs.B, me.B, rtol=0, atol=1e-6)
    np.testing.assert_allclose(cs.dx0, 0.0, atol=1e-9)


def test_gains_from_a_cs_only_plant_equal_the_model_exchange_gains(plant_fmus, nonlinear_cs):
    """The leader's gain (the unique per-axis placement) and the follower's LQR gain agree
    to 1e-5 relative; the closed-loop poles to 1e-6."""
    me = {k: linear_model_from_plant(plant_fmus["Nonlinear"], start={"m": m})
          for k, m in (("leader", 2.0), ("follower", 0.64))}
    cs = {k: linear_model_from_plant(nonlinear_cs, start={"m": m})
          for k, m in (("leader", 2.0), ("follower", 0.64))}
    lead_me, lead_cs = design_leader(me["leader"]), design_leader(cs["leader"])
    np.testing.assert_allclose(lead_cs.K, lead_me.K, rtol=1e-5,
                               atol=1e-8 * np.abs(lead_me.K).max())
    for pole in np.linalg.eigvals(lead_me.A_cl):
        assert np.abs(np.linalg.eigvals(lead_cs.A_cl) - pole).min() < 1e-6, pole
    f_me = design_follower(me["follower"], lead_me)
    f_cs = design_follower(cs["follower"], lead_me)
    np.testing.assert_allclose(f_cs.K, f_me.K, rtol=1e-5, atol=1e-8 * np.abs(f_me.K).max())


def test_a_cs_only_plant_that_cannot_save_its_state_is_refused(plant_fmus, tmp_path):
    path = cs_only(plant_fmus["Nonlinear"], tmp_path / "NoSave.fmu", can_save=False)
    with pytest.raises(FMUError, match=r"NoSave\.fmu: .*cannot save its state "
                                       r"\(canGetAndSetFMUstate is false\)"):
        linearize_plant(path)


def test_analyze_or_run_from_plant_accepts_a_cs_only_plant(nonlinear_cs, tmp_path, capsys):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenario"))
    from scenario_files import base_scenario, to_toml

    scenario = tmp_path / "s.toml"
    data = base_scenario(nonlinear_cs, stop_time=0.5)
    data["design"] = {"method": "from-plant"}
    scenario.write_text(to_toml(data))
    assert cli.main(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-figures",
                     "--no-progress"]) == 0
