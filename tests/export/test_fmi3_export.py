"""FMI 3.0 export: valid FMUs that give the same results as the FMI 2.0 ones.

Both are built from the same generated model code; the FMI 3.0 FMUs are checked by fmpy's
validation, run by fmpy's ``simulate_fmu`` (Co-Simulation and Model Exchange) against the
FMI 2.0 FMUs and against the scipy reference of the plant equations, and their binaries
against the FMI 3.0 headers.
"""

from __future__ import annotations

import ctypes
import re
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from fmpy_driver import held_input_table, input_table, states_at
from plant_equations import INPUTS, RHS, STATES, zoh_reference

from cosim_formation.cli import main
from cosim_formation.export import build_fmus
from cosim_formation.fmu.platform import fmi_header_dir

REPO = Path(__file__).resolve().parents[2]
MODELS = ["LinearHover", "Nonlinear"]
STEP = 0.01
STOP = 10.0
TIMES = np.round(np.arange(0.0, STOP + STEP / 2, STEP), 12)
START = {"x0": 1.0, "y0": -2.0, "z0": 3.0, "m": 0.64, "c_drag": 0.05}


@pytest.fixture(scope="module")
def fmi3_fmus(fmi3_plant_fmus):
    assert sorted(fmi3_plant_fmus) == sorted(MODELS)
    return fmi3_plant_fmus


def sine_inputs(t):
    u = np.zeros((len(t), len(INPUTS)))
    u[:, 0] = 0.2 * np.sin(1.3 * t)
    u[:, 1] = 0.01 * np.cos(0.4 * t)
    u[:, 2] = 0.004 * np.sin(0.7 * t)
    u[:, 3] = -0.003 * np.cos(0.5 * t)
    u[:, 4] = 0.5
    return u


def simulate(path, fmi_type):
    make = held_input_table if fmi_type == "ModelExchange" else input_table
    return states_at(fmpy.simulate_fmu(
        str(path), fmi_type=fmi_type, stop_time=STOP, output_interval=STEP,
        start_values=START, input=make(TIMES, sine_inputs(TIMES)), output=list(STATES),
        relative_tolerance=1e-12,
    ), TIMES)


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validates_the_fmi3_fmu(fmi3_fmus, model):
    assert validate_fmu(str(fmi3_fmus[model])) == []
    md = fmpy.read_model_description(str(fmi3_fmus[model]))
    assert md.fmiVersion == "3.0"
    assert md.coSimulation is not None and md.modelExchange is not None
    independent = [v for v in md.modelVariables if v.causality == "independent"]
    assert [(v.name, v.type) for v in independent] == [("time", "Float64")]
    assert len(md.derivatives) == 12
    assert {v.name for v in md.modelVariables if v.causality == "output"} >= set(STATES)


@pytest.mark.parametrize("model", MODELS)
def test_build_description_lists_the_sources_that_build_the_binary(fmi3_fmus, model, tmp_path):
    with zipfile.ZipFile(fmi3_fmus[model]) as archive:
        archive.extractall(tmp_path)
    root = ET.parse(tmp_path / "sources" / "buildDescription.xml").getroot()
    assert root.get("fmiVersion") == "3.0"
    (config,) = root.findall("BuildConfiguration")
    assert config.get("modelIdentifier") == model
    files = [f.get("name") for f in config.iter("SourceFile")]
    assert "fmi3_shell.c" in files and f"{model}_casadi.c" in files
    assert all((tmp_path / "sources" / name).is_file() for name in files)
    # The shipped binary exports every function the FMI 3.0 header declares.
    header = (fmi_header_dir() / "fmi3Functions.h").read_text()
    declared = re.findall(r"^#define (fmi3\w+)\s+fmi3FullName\(", header, re.MULTILINE)
    assert len(declared) > 60
    library = ctypes.CDLL(str(next((tmp_path / "binaries").rglob(f"{model}.so"))))
    missing = [name for name in declared if not hasattr(library, name)]
    assert missing == []


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("model", MODELS)
def test_fmi3_gives_the_fmi2_results(plant_fmus, fmi3_fmus, model, fmi_type):
    fmi2 = simulate(plant_fmus[model], fmi_type)
    fmi3 = simulate(fmi3_fmus[model], fmi_type)
    assert np.abs(fmi2 - fmi3).max() <= 1e-12, model
    assert np.abs(fmi3[-1] - fmi3[0]).max() > 0.1  # the vehicle moved


@pytest.mark.parametrize("model", MODELS)
def test_fmi3_co_simulation_matches_scipy(fmi3_fmus, model):
    s0 = np.zeros(12)
    s0[[0, 2, 4]] = START["x0"], START["y0"], START["z0"]
    reference = zoh_reference(RHS[model], s0, TIMES, sine_inputs(TIMES), g=9.81,
                              m=START["m"], c_drag=START["c_drag"])
    assert np.abs(simulate(fmi3_fmus[model], "CoSimulation") - reference).max() <= 1e-6


def test_directional_and_adjoint_derivatives(fmi3_fmus, tmp_path):
    """d der(vx)/d theta = -g and d der(vz)/d u1 = 1/m for the linear model (eq. 2)."""
    path = fmi3_fmus["LinearHover"]
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmpy.extract(str(path), str(tmp_path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(tmp_path),
                    modelIdentifier="LinearHover", instanceName="jac")
    fmu.instantiate()
    try:
        fmu.setFloat64([vr["m"], vr["g"]], [2.0, 9.5])
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        unknowns = [vr["der(vx)"], vr["der(vz)"], vr["x"]]
        knowns = [vr["theta"], vr["u1"], vr["x"]]
        jac = np.column_stack([
            fmu.getDirectionalDerivative(unknowns, knowns, list(np.eye(3)[j]))
            for j in range(3)])
        expected = np.array([[-9.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 1.0]])
        np.testing.assert_allclose(jac, expected, rtol=0, atol=1e-15)
        adjoint = np.vstack([fmu.getAdjointDerivative(unknowns, knowns, list(np.eye(3)[i]))
                             for i in range(3)])
        np.testing.assert_allclose(adjoint, expected, rtol=0, atol=1e-15)
        fmu.doStep(0.0, 0.25)
        assert fmu.getFloat64([vr["time"]]) == [0.25]
        fmu.terminate()
    finally:
        fmu.freeInstance()


@pytest.mark.slow
def test_two_fmi3_builds_are_byte_identical(fmi3_fmus, tmp_path):
    again = build_fmus(out_dir=tmp_path, models=MODELS, modelica_dir=REPO / "modelica",
                       fmi_version=3)

    def contents(path):
        with zipfile.ZipFile(path) as archive:
            return {n: archive.read(n) for n in archive.namelist()
                    if n == "modelDescription.xml" or n.startswith("sources/")}

    for name, path in again.items():
        assert contents(path) == contents(fmi3_fmus[name]), name
    readme = (tmp_path / "README.md").read_text()
    assert "Each FMU is FMI 3.0" in readme and "build-fmus --fmi-version 3" in readme


def test_fmi3_and_fmi2_tokens_differ(plant_fmus, fmi3_fmus):
    for model in MODELS:
        fmi2 = fmpy.read_model_description(str(plant_fmus[model])).guid
        fmi3 = fmpy.read_model_description(str(fmi3_fmus[model])).guid
        assert fmi2 != fmi3 and re.fullmatch(r"\{[0-9a-f-]{36}\}", fmi3)


@pytest.mark.slow
def test_cli_writes_fmi3_fmus_beside_the_fmi2_ones(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    shutil.copytree(REPO / "modelica", tmp_path / "modelica")
    assert main(["build-fmus", "--fmi-version", "3", "--model", "LinearHover"]) == 0
    assert "LinearHover: fmus/fmi3/LinearHover.fmu" in capsys.readouterr().out
    assert fmpy.read_model_description("fmus/fmi3/LinearHover.fmu").fmiVersion == "3.0"
    assert (tmp_path / "fmus" / "fmi3" / "README.md").is_file()
    assert not (tmp_path / "fmus" / "README.md").exists()
