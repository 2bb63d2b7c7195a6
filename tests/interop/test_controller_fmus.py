"""The controller FMUs give the U of cosim_formation.control for the same inputs.

Random leader and follower states, commands, separations and integrator states; the FMU
(FMI 2.0 and 3.0, run by fmpy) against ``leader_control`` / ``follower_control`` with the
paper's designs, whose gains the FMU receives through ``*_parameters``.
"""

from __future__ import annotations

import shutil
import tempfile
from contextlib import contextmanager

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from cosim_formation.blocks.controllers.fmu import (
    follower_parameters,
    leader_parameters,
    matrix_parameters,
)
from cosim_formation.control import follower_control, leader_control
from cosim_formation.errors import ExportError
from cosim_formation.fmu.plant import OUTPUTS

#: these tests build FMUs of their own (several seconds each)
pytestmark = pytest.mark.slow

STATES = list(OUTPUTS)
AXES = ("x", "y", "z")
RNG_SEED = 20240607


@contextmanager
def instance(path, start):
    """An initialised fmpy slave of an FMI 2.0 or 3.0 FMU, with name-based get/set."""
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = tempfile.mkdtemp(prefix="ctrl-")
    fmpy.extract(str(path), folder)
    v3 = md.fmiVersion.startswith("3")
    cls = FMU3Slave if v3 else FMU2Slave
    fmu = cls(guid=md.guid, unzipDirectory=folder,
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ctrl")
    fmu.instantiate()
    set_, get_ = (fmu.setFloat64, fmu.getFloat64) if v3 else (fmu.setReal, fmu.getReal)
    try:
        if not v3:
            fmu.setupExperiment(startTime=0.0)
        set_([vr[n] for n in start], list(start.values()))
        if v3:
            fmu.enterInitializationMode(startTime=0.0)
        else:
            fmu.enterInitializationMode()
        fmu.exitInitializationMode()

        def put(values):
            set_([vr[n] for n in values], [float(v) for v in values.values()])

        def read(names):
            return np.array(get_([vr[n] for n in names]))

        yield fmu, put, read
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.parametrize("version", [2, 3])
def test_leader_fmu_gives_leader_control(controller_fmus, paper_designs, version):
    leader, _ = paper_designs
    rng = np.random.default_rng(RNG_SEED)
    path = controller_fmus[version]["LeaderStateFeedback"]
    with instance(path, leader_parameters(leader)) as (_, put, read):
        for _ in range(20):
            x, r = rng.normal(size=12), rng.normal(size=3)
            put({**dict(zip(STATES, x, strict=True)),
                 **{f"r_{a}": v for a, v in zip(AXES, r, strict=True)}})
            expected = leader_control(leader, x=x, r=r)
            got = read(["u1", "u2", "u3", "u4"])
            assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())
            assert np.abs(expected).max() > 0.1


@pytest.mark.parametrize("version", [2, 3])
def test_follower_fmu_gives_follower_control_and_integrates_e_y(controller_fmus, paper_designs,
                                                                version):
    _, follower = paper_designs
    rng = np.random.default_rng(RNG_SEED + version)
    e_y0 = rng.normal(size=3)
    start = {**follower_parameters(follower),
             **{f"ey_{a}": v for a, v in zip(AXES, e_y0, strict=True)}}
    path = controller_fmus[version]["FollowerLQRPI"]
    with instance(path, start) as (fmu, put, read):
        e_y, t, h = e_y0, 0.0, 0.01
        for _ in range(20):
            x_f, x_l, y_l, d = (rng.normal(size=12), rng.normal(size=12), rng.normal(size=3),
                                rng.normal(size=3))
            put({**dict(zip(STATES, x_f, strict=True)),
                 **{f"{n}_L": v for n, v in zip(STATES, x_l, strict=True)},
                 **{f"yl_{a}": v for a, v in zip(AXES, y_l, strict=True)},
                 **{f"d_{a}": v for a, v in zip(AXES, d, strict=True)}})
            expected = follower_control(follower, e_y=e_y, x_f=x_f, x_l=x_l, separation=d)
            got = read(["u1", "u2", "u3", "u4"])
            assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())
            np.testing.assert_allclose(read(["ey_x", "ey_y", "ey_z"]), e_y, rtol=0, atol=1e-13)
            fmu.doStep(t, h)  # inputs held: e_y gains h (Y_F - Y_L - d)
            e_y = e_y + h * (x_f[[0, 2, 4]] - y_l - d)
            t = round(t + h, 12)


def test_gain_parameters_are_named_one_based_and_checked():
    values = matrix_parameters("K", np.arange(6.0).reshape(2, 3), shape=(2, 3))
    assert values["K[1,1]"] == 0.0 and values["K[2,3]"] == 5.0 and len(values) == 6
    with pytest.raises(ExportError, match=r"gain K: expected shape \(4, 12\), got \(2, 3\)"):
        matrix_parameters("K", np.zeros((2, 3)), shape=(4, 12))
    with pytest.raises(ExportError, match="not finite"):
        matrix_parameters("K", np.full((2, 3), np.nan), shape=(2, 3))


def test_controller_fmus_validate_and_name_their_gains(controller_fmus):
    from fmpy.validation import validate_fmu

    for version in (2, 3):
        for name, path in controller_fmus[version].items():
            assert validate_fmu(str(path)) == [], (version, name)
        md = fmpy.read_model_description(str(controller_fmus[version]["FollowerLQRPI"]))
        parameters = {v.name for v in md.modelVariables if v.causality == "parameter"}
        assert {"K_I[4,3]", "K_XF[4,12]", "K_XL[1,1]"} <= parameters
        assert [v.name for v in md.modelVariables if v.causality == "output"] == [
            "ey_x", "ey_y", "ey_z", "u1", "u2", "u3", "u4"]


def test_cli_exports_the_controllers_package(tmp_path, monkeypatch, capsys):
    from pathlib import Path

    from cosim_formation.cli import main

    repo = Path(__file__).resolve().parents[2]
    monkeypatch.chdir(tmp_path)
    args = ["build-fmus", "--package", "Controllers", "--modelica", str(repo / "modelica"),
            "--model", "LeaderStateFeedback"]
    assert main(args) == 0
    assert "fmus/controllers/LeaderStateFeedback.fmu" in capsys.readouterr().out
    assert "build-fmus --package Controllers" in Path("fmus/controllers/README.md").read_text()
    assert main(["build-fmus", "--package", "Nope", "--modelica", str(repo / "modelica")]) == 2
    assert "package QuadcopterFormation.Nope has no models" in capsys.readouterr().err
