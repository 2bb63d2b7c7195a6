import numpy as np
import pytest

from cosim_formation.control.models import STATE_NAMES, LinearModel, linear_model
from cosim_formation.errors import ControlDesignError


def _state(**values):
    x = np.zeros(12)
    for name, value in values.items():
        x[STATE_NAMES.index(name)] = value
    return x


def test_dynamics_follow_equation_2():
    m, g = 0.64, 9.7
    model = linear_model(mass=m, g=g)
    x = _state(vx=0.3, vy=-0.2, vz=0.1, theta=0.05, phi=-0.02, dpsi=0.4, dtheta=0.7, dphi=0.9)
    u = np.array([1.5, 0.2, -0.3, 0.4])
    dx = dict(zip(STATE_NAMES, model.A @ x + model.B @ u, strict=True))
    assert dx["x"] == pytest.approx(0.3)
    assert dx["vx"] == pytest.approx(-g * 0.05)
    assert dx["y"] == pytest.approx(-0.2)
    assert dx["vy"] == pytest.approx(g * -0.02)
    assert dx["vz"] == pytest.approx(1.5 / m)
    assert dx["psi"] == pytest.approx(0.4)
    assert dx["dpsi"] == pytest.approx(0.2)
    assert dx["dtheta"] == pytest.approx(-0.3)
    assert dx["dphi"] == pytest.approx(0.4)
    assert model.C @ _state(x=1.0, y=2.0, z=3.0, vx=9.0) == pytest.approx([1.0, 2.0, 3.0])


def test_output_embedding_inverts_c():
    model = linear_model(mass=2.0)
    E = model.output_embedding()
    np.testing.assert_array_equal(model.C @ E, np.eye(3))
    assert np.all(model.A @ E == 0.0)  # positions are pure integrators


def test_matrices_are_read_only():
    model = linear_model(mass=2.0)
    with pytest.raises(ValueError, match="read-only"):
        model.A[0, 0] = 1.0


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan")])
def test_bad_mass(mass):
    with pytest.raises(ControlDesignError, match="mass"):
        linear_model(mass=mass)


def test_wrong_matrix_size_is_named():
    with pytest.raises(ControlDesignError, match=r"B: expected size 12x4, found 12x3"):
        LinearModel(A=np.zeros((12, 12)), B=np.zeros((12, 3)), C=np.zeros((3, 12)))
