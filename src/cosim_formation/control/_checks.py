"""Argument checks shared by the design functions; each raises ControlDesignError."""

from __future__ import annotations

import numpy as np

from cosim_formation.errors import ControlDesignError


def matrix(name: str, value: object, shape: tuple[int, int]) -> np.ndarray:
    """Return ``value`` as a finite float matrix of ``shape`` or raise.

    Parameters
    ----------
    name : str
        Name of the matrix, used in the message.
    value : array_like
        The matrix.
    shape : tuple of int
        Expected shape (rows, columns).

    Returns
    -------
    numpy.ndarray
        A float copy, shape ``shape``.

    Raises
    ------
    ControlDesignError
        If the shape differs or an entry is not finite.

    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ControlDesignError(f"{name}: expected a real matrix of size "
                                 f"{shape[0]}x{shape[1]}, found {value!r}") from exc
    if array.shape != shape:
        found = "x".join(str(n) for n in array.shape) or "a scalar"
        raise ControlDesignError(
            f"{name}: expected size {shape[0]}x{shape[1]}, found {found}")
    if not np.all(np.isfinite(array)):
        raise ControlDesignError(f"{name}: entries must be finite, found {array!r}")
    return array


def weight(name: str, value: object, size: int, *, definite: bool) -> np.ndarray:
    """Return a symmetric weight matrix from a diagonal (size,) or a full (size, size).

    Parameters
    ----------
    name : str
        Name of the weight (``"Q"``, ``"R"``), used in the message.
    value : array_like
        Diagonal entries, shape (size,), or the matrix, shape (size, size).
    size : int
        Expected dimension.
    definite : bool
        Require positive definiteness (True, for R) or semi-definiteness (False, for Q).

    Returns
    -------
    numpy.ndarray
        The weight, shape (size, size).

    Raises
    ------
    ControlDesignError
        On a wrong size, an asymmetric matrix, or a matrix that is not (semi-)definite.

    """
    array = np.array(value, dtype=float)
    if array.ndim == 1:
        if array.shape != (size,):
            raise ControlDesignError(
                f"{name}: expected {size} diagonal entries or a {size}x{size} matrix, "
                f"found {array.shape[0]} entries")
        array = np.diag(array)
    array = matrix(name, array, (size, size))
    if not np.allclose(array, array.T, rtol=1e-12, atol=1e-12 * np.abs(array).max()):
        raise ControlDesignError(f"{name}: expected a symmetric matrix")
    smallest = float(np.linalg.eigvalsh(array).min())
    scale = max(float(np.abs(array).max()), 1.0)
    if (smallest <= 1e-12 * scale) if definite else (smallest < -1e-12 * scale):
        kind = "positive definite" if definite else "positive semi-definite"
        raise ControlDesignError(
            f"{name}: expected a {kind} matrix, found smallest eigenvalue {smallest:.6g}")
    return array


def poles(name: str, value: object, count: int) -> np.ndarray:
    """Return a list of desired poles as a complex array of ``count`` entries.

    Parameters
    ----------
    name : str
        Name used in the message.
    value : array_like
        Complex poles, shape (count,).
    count : int
        Expected number of poles (the state dimension).

    Returns
    -------
    numpy.ndarray
        Complex poles, shape (count,).

    Raises
    ------
    ControlDesignError
        On a wrong count, non-finite entries or complex poles without their conjugate.

    """
    array = np.atleast_1d(np.array(value, dtype=complex))
    if array.ndim != 1 or array.size != count:
        raise ControlDesignError(
            f"{name}: expected {count} poles (one per state), found {array.size}")
    if not np.all(np.isfinite(array)):
        raise ControlDesignError(f"{name}: poles must be finite")
    if not np.allclose(np.sort_complex(array), np.sort_complex(array.conj())):
        raise ControlDesignError(f"{name}: complex poles must come in conjugate pairs")
    return array
