"""Linearisation of our plant FMUs through Model Exchange, against eq. (2) and closed forms."""

import numpy as np
import pytest

from cosim_formation.control.models import linear_model
from cosim_formation.errors import FMUError
from cosim_formation.fmu.linearize import linearize_fmu, linearize_plant
from cosim_formation.fmu.plant import OUTPUTS

METHODS = ("directional", "finite-differences")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("mass", [0.64, 2.0])
def test_nonlinear_plant_linearises_to_equation_2(plant_fmus, method, mass):
    lin = linearize_plant(plant_fmus["Nonlinear"], start={"m": mass}, method=method)
    ref = linear_model(mass=mass, g=9.81)
    assert lin.method == method
    assert lin.state_names == tuple(OUTPUTS)
    np.testing.assert_allclose(lin.A, ref.A, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lin.B, ref.B, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lin.C, np.eye(12), rtol=0, atol=1e-6)
    np.testing.assert_allclose(lin.D, 0.0, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lin.dx0, 0.0, rtol=0, atol=1e-12)


def test_linear_hover_plant_linearises_exactly(plant_fmus):
    lin = linearize_plant(plant_fmus["LinearHover"], start={"m": 2.0, "g": 9.7})
    ref = linear_model(mass=2.0, g=9.7)
    np.testing.assert_array_equal(lin.A, ref.A)
    np.testing.assert_array_equal(lin.B, ref.B)
    np.testing.assert_array_equal(lin.C, np.eye(12))
    np.testing.assert_array_equal(lin.D, np.zeros((12, 4)))


@pytest.mark.parametrize("model", ["LinearHover", "Nonlinear", "HighFidelity"])
def test_finite_differences_agree_with_directional_derivatives(plant_fmus, model):
    exact = linearize_plant(plant_fmus[model], method="directional")
    approx = linearize_plant(plant_fmus[model], method="finite-differences")
    for name in "ABCD":
        a, b = getattr(exact, name), getattr(approx, name)
        np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(a).max()))


def test_high_fidelity_rotor_rows_follow_the_allocation(plant_fmus):
    """d(w_i)/dt = (w_c,i - w_i)/tau_m with w_c^2 from the mixer: closed-form B entries."""
    m, g, kf, km, arm, tau = 0.64, 9.81, 3.13e-5, 7.5e-7, 0.23, 0.02
    ixx, iyy, izz = 7.5e-3, 7.5e-3, 1.3e-2
    lin = linearize_plant(plant_fmus["HighFidelity"])
    assert len(lin.state_names) == 16
    w_h = np.sqrt(m * g / (4 * kf))
    np.testing.assert_allclose(lin.x0[[lin.state_names.index(f"w{i}") for i in range(1, 5)]],
                               w_h, rtol=1e-14)
    np.testing.assert_allclose(lin.dx0, 0.0, atol=1e-10)
    # d(w_i^2)/d[u1 u2 u3 u4] from the mixer (torques -Ixx u4, -Iyy u3, Izz u2)
    t, r, p, y = 1 / (4 * kf), ixx / (2 * kf * arm), iyy / (2 * kf * arm), izz / (4 * km)
    d_w2 = {"w1": (t, y, p, 0.0), "w2": (t, -y, 0.0, -r),
            "w3": (t, y, -p, 0.0), "w4": (t, -y, 0.0, r)}
    # d(w_i)/dt = (sqrt(w_c,i^2) - w_i)/tau: divide by 2 w_h and by tau
    for rotor, row in d_w2.items():
        i = lin.state_names.index(rotor)
        np.testing.assert_allclose(lin.B[i], np.array(row) / (2 * w_h * tau), rtol=1e-12)
        assert lin.A[i, i] == pytest.approx(-1 / tau, rel=1e-12)


def test_a_co_simulation_only_fmu_is_refused(mock_fmus):
    # the generic linearisation needs Model Exchange; a CS-only plant takes the route of
    # tests/fmu/test_linearize_cs.py, which first checks the plant interface
    with pytest.raises(FMUError, match="no Model Exchange interface"):
        linearize_fmu(mock_fmus[2], inputs=["u"], outputs=["x"])
    with pytest.raises(FMUError, match="does not offer the plant interface"):
        linearize_plant(mock_fmus[2])


def test_an_unknown_name_is_refused_listing_the_offered(plant_fmus):
    with pytest.raises(FMUError, match=r"no real input variable 'thrust'.*'u1'"):
        linearize_fmu(plant_fmus["Nonlinear"], inputs=["thrust"], outputs=["x"])


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(FMUError, match="no FMU file"):
        linearize_plant(tmp_path / "none.fmu")
