"""Behaviour of one FMU binary: instances, parameters, FMU state, derivatives, sources."""

from __future__ import annotations

import subprocess
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy_driver import cs_instance, get, set_inputs
from plant_equations import STATES, nonlinear_rhs, zoh_reference

from cosim_formation.fmu.platform import fmi2_platform

H = 0.01


def run(fmu, refs, steps, *, t0=0.0, inputs=None):
    out = []
    for k in range(steps):
        if inputs:
            set_inputs(fmu, refs, inputs)
        fmu.doStep(currentCommunicationPoint=t0 + k * H, communicationStepSize=H)
        out.append(get(fmu, refs, STATES))
    return np.array(out)


def test_two_instances_with_different_parameters_stay_independent(plant_fmus):
    path = plant_fmus["Nonlinear"]
    u = {"u1": 0.5, "u3": 0.001}
    with cs_instance(path, name="light", start={"m": 0.64, "x0": 1.0}) as (a, refs), \
            cs_instance(path, name="heavy", start={"m": 2.0, "x0": -1.0}) as (b, _):
        # Interleave the calls: any shared state would show.
        out_a, out_b = [], []
        for k in range(300):
            set_inputs(a, refs, u)
            set_inputs(b, refs, u)
            a.doStep(k * H, H)
            b.doStep(k * H, H)
            out_a.append(get(a, refs, STATES))
            out_b.append(get(b, refs, STATES))
    times = np.arange(301) * H
    inputs = np.tile([0.5, 0, 0.001, 0, 0, 0, 0], (301, 1))
    for out, m, x0 in ((out_a, 0.64, 1.0), (out_b, 2.0, -1.0)):
        s0 = np.zeros(12)
        s0[0] = x0
        ref = zoh_reference(nonlinear_rhs, s0, times, inputs, m=m, g=9.81)
        assert np.abs(np.array(out) - ref[1:]).max() < 1e-9


def test_parameters_are_set_before_initialisation_and_refused_after(plant_fmus):
    with cs_instance(plant_fmus["LinearHover"], start={"x0": 1.5, "y0": 2.5, "z0": 3.5,
                                                      "tolerance": 1e-10}) as (fmu, refs):
        assert get(fmu, refs, ["x", "y", "z", "tolerance"]) == [1.5, 2.5, 3.5, 1e-10]
        with pytest.raises(FMICallException):
            fmu.setReal([refs["m"]], [1.0])


def test_restoring_a_saved_state_reproduces_the_trajectory_exactly(plant_fmus):
    u = {"u1": 0.2, "u2": 0.01, "u3": 0.002, "u4": -0.001}
    with cs_instance(plant_fmus["Nonlinear"], start={"z0": 1.0}) as (fmu, refs):
        run(fmu, refs, 100, inputs=u)
        state = fmu.getFMUState()
        first = run(fmu, refs, 200, t0=1.0, inputs=u)
        fmu.setFMUState(state)
        second = run(fmu, refs, 200, t0=1.0, inputs=u)
        serialized = fmu.serializeFMUstate(state)
        fmu.freeFMUState(state)
    np.testing.assert_array_equal(first, second)
    # A serialised state restored into another instance continues the same way.
    with cs_instance(plant_fmus["Nonlinear"], name="other") as (other, refs):
        other.setFMUState(other.deSerializeFMUstate(serialized))
        third = run(other, refs, 200, t0=1.0, inputs=u)
    np.testing.assert_array_equal(first, third)


def test_directional_derivatives_at_hover_equal_paper_eq_2(plant_fmus):
    """The Jacobian of the nonlinear model at hover is the linear model of eq. (2)."""
    m, g = 0.64, 9.81
    with cs_instance(plant_fmus["Nonlinear"], start={"m": m}) as (fmu, refs):
        known = [refs[n] for n in STATES] + [refs[n] for n in ("u1", "u2", "u3", "u4")]
        unknown = [refs[f"der({n})"] for n in STATES]
        columns = []
        for j in range(len(known)):
            seed = [0.0] * len(known)
            seed[j] = 1.0
            columns.append(fmu.getDirectionalDerivative(unknown, known, seed))
    jac = np.array(columns).T
    A = np.zeros((12, 12))
    for i in (0, 2, 4, 6, 8, 10):
        A[i, i + 1] = 1.0
    A[1, 8], A[3, 10] = -g, g
    B = np.zeros((12, 4))
    B[5, 0], B[7, 1], B[9, 2], B[11, 3] = 1 / m, 1.0, 1.0, 1.0
    np.testing.assert_allclose(jac, np.hstack([A, B]), atol=1e-12)


def test_a_non_finite_input_fails_the_step_with_a_message(plant_fmus):
    with cs_instance(plant_fmus["Nonlinear"]) as (fmu, refs):
        set_inputs(fmu, refs, {"u1": float("nan")})
        with pytest.raises(FMICallException, match="fmi2DoStep"):
            fmu.doStep(0.0, H)


def test_the_sources_alone_build_a_working_binary(plant_fmus, tmp_path):
    """Another platform builds the FMU from sources/: compile them and fly the result."""
    path = plant_fmus["Nonlinear"]
    md = fmpy.read_model_description(str(path))
    unzipped = tmp_path / "fmu"
    with zipfile.ZipFile(path) as archive:
        archive.extractall(unzipped)
    library = unzipped / "binaries" / fmi2_platform() / "Nonlinear.so"
    library.unlink()
    sources = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-I", str(unzipped / "sources"),
                    "-o", str(library), *[str(unzipped / "sources" / s) for s in sources],
                    "-lm"], check=True)
    rebuilt = tmp_path / "Rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as archive:
        for file in sorted(p for p in unzipped.rglob("*") if p.is_file()):
            archive.write(file, file.relative_to(unzipped).as_posix())
    u = {"u1": 0.1, "u3": 0.002}
    with cs_instance(path) as (a, refs), cs_instance(rebuilt) as (b, _):
        np.testing.assert_allclose(run(a, refs, 100, inputs=u), run(b, refs, 100, inputs=u),
                                   rtol=0, atol=1e-12)
