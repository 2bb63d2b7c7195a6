import control as ct
import numpy as np
import pytest

from cosim_formation.control.norms import hinf_norm, matrix_inf_norm, singular_values


def sweep_peak(A, B, C, D, omega):
    """Independent reference: python-control's frequency response on a grid."""
    response = ct.frequency_response(ct.ss(A, B, C, D), omega)
    G = np.moveaxis(np.asarray(response.complex).reshape(C.shape[0], B.shape[1], -1), -1, 0)
    sv = np.linalg.svd(G, compute_uv=False)[:, 0]
    return sv.max(), omega[sv.argmax()]


def test_first_order_closed_form():
    a, b = 2.5, -4.0
    result = hinf_norm(np.array([[-a]]), np.array([[b]]), np.array([[1.0]]))
    assert result.norm == pytest.approx(abs(b) / a, rel=1e-9)
    assert result.peak_frequency == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.3, 0.6])
def test_second_order_resonance(zeta):
    wn = 3.0
    A = np.array([[0.0, 1.0], [-wn**2, -2 * zeta * wn]])
    B, C = np.array([[0.0], [wn**2]]), np.array([[1.0, 0.0]])
    result = hinf_norm(A, B, C)
    assert result.norm == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta**2)), rel=1e-8)
    assert result.peak_frequency == pytest.approx(wn * np.sqrt(1 - 2 * zeta**2), rel=1e-4)
    assert result.db == pytest.approx(20 * np.log10(result.norm))


@pytest.mark.parametrize("seed", range(6))
def test_random_systems_against_a_sweep(seed):
    rng = np.random.default_rng(seed)
    n, m, p = 6, 3, 2
    sys = ct.rss(n, p, m, strictly_proper=False)
    # make the poles distinct from the imaginary axis in a reproducible way
    A = sys.A - 0.05 * np.eye(n)
    B, C, D = rng.normal(size=(n, m)), rng.normal(size=(p, n)), 0.3 * rng.normal(size=(p, m))
    result = hinf_norm(A, B, C, D)
    omega = np.unique(np.concatenate([np.logspace(-3, 3, 20000),
                                      result.peak_frequency + np.linspace(-1e-3, 1e-3, 201)]))
    omega = omega[omega >= 0]
    peak, _ = sweep_peak(A, B, C, D, omega)
    assert peak <= result.norm * (1 + 1e-9)  # the sweep only finds lower bounds
    assert result.norm == pytest.approx(peak, rel=1e-6)
    assert result.upper_bound >= result.norm


def test_unstable_system_is_infinite():
    result = hinf_norm(np.array([[0.1]]), np.array([[1.0]]), np.array([[1.0]]))
    assert result.norm == float("inf")


def test_singular_values_match_python_control():
    rng = np.random.default_rng(7)
    A = -np.eye(4) + 0.5 * rng.normal(size=(4, 4))
    A -= (np.linalg.eigvals(A).real.max() + 0.5) * np.eye(4)
    B, C = rng.normal(size=(4, 2)), rng.normal(size=(3, 4))
    omega = np.logspace(-2, 2, 50)
    ours = singular_values(A, B, C, None, omega)
    ref = ct.singular_values_response(ct.ss(A, B, C, 0), omega)
    np.testing.assert_allclose(ours.T, np.abs(np.asarray(ref.frdata)[:, 0, :]), rtol=1e-10)


def test_matrix_inf_norm_is_max_row_sum():
    M = np.array([[1.0, -2.0, 3.0], [-4.0, 0.5, 0.0]])
    assert matrix_inf_norm(M) == pytest.approx(6.0)
