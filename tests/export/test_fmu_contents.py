"""The built FMUs: fmpy's validation, the plant interface, units and descriptions."""

from __future__ import annotations

import zipfile

import fmpy
import pytest
from fmpy.validation import validate_fmu
from plant_equations import INPUTS, STATES

from cosim_formation.fmu.platform import fmi2_platform

UNITS = {
    "x": "m", "vx": "m/s", "y": "m", "vy": "m/s", "z": "m", "vz": "m/s",
    "psi": "rad", "dpsi": "rad/s", "theta": "rad", "dtheta": "rad/s", "phi": "rad",
    "dphi": "rad/s", "u1": "N", "u2": "rad/s2", "u3": "rad/s2", "u4": "rad/s2",
    "wind_x": "m/s", "wind_y": "m/s", "wind_z": "m/s", "m": "kg", "g": "m/s2",
    "x0": "m", "y0": "m", "z0": "m",
}
MODELS = ["LinearHover", "Nonlinear"]


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validation_finds_no_problem(plant_fmus, model):
    assert validate_fmu(str(plant_fmus[model])) == []


@pytest.mark.parametrize("model", MODELS)
def test_offers_the_plant_interface_in_si_units(plant_fmus, model):
    md = fmpy.read_model_description(str(plant_fmus[model]))
    variables = {v.name: v for v in md.modelVariables}
    for name in STATES:
        assert variables[name].causality == "output", name
    for name in INPUTS:
        assert variables[name].causality == "input", name
    for name in ("m", "g", "x0", "y0", "z0", "tolerance"):
        assert variables[name].causality == "parameter", name
        assert variables[name].variability == "fixed", name
    for name, unit in UNITS.items():
        assert variables[name].unit == unit, name
    assert [o.variable.name for o in md.outputs] == list(STATES)
    assert len(md.derivatives) == 12


@pytest.mark.parametrize("model", MODELS)
def test_every_variable_has_a_description_and_a_unit(plant_fmus, model):
    md = fmpy.read_model_description(str(plant_fmus[model]))
    for v in md.modelVariables:
        assert v.description, v.name
        assert v.unit, v.name


@pytest.mark.parametrize("model", MODELS)
def test_both_interfaces_binary_and_sources(plant_fmus, model):
    md = fmpy.read_model_description(str(plant_fmus[model]))
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None and md.modelExchange is not None
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    with zipfile.ZipFile(plant_fmus[model]) as archive:
        names = set(archive.namelist())
    assert f"binaries/{fmi2_platform()}/{model}.so" in names
    sources = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert sources
    for source in sources:
        assert f"sources/{source}" in names
    assert "sources/fmi2Functions.h" in names


@pytest.mark.parametrize("model", MODELS)
def test_initial_position_comes_from_the_parameters(plant_fmus, model):
    md = fmpy.read_model_description(str(plant_fmus[model]))
    variables = {v.name: v for v in md.modelVariables}
    for axis in "xyz":
        assert variables[axis].initial == "calculated"
        unknown = next(u for u in md.initialUnknowns if u.variable.name == axis)
        assert [d.name for d in unknown.dependencies] == [f"{axis}0"]
