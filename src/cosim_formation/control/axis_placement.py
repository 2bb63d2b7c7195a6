"""Pole placement axis by axis: one single-input chain at a time, a unique gain.

The hover model of eq. (2) splits into chains that share no state and no input: x-theta
(x, vx, theta, dtheta; u3), y-phi (y, vy, phi, dphi; u4), z (z, vz; u1) and psi (psi,
dpsi; u2). Each chain has one input, and a controllable single-input pair (a, b) of size
k has exactly one gain row that places k given poles (Ackermann):

    k_c = e_k^T W^-1 p(a),   W = [b, a b, ..., a^(k-1) b],

with p the monic polynomial of the chain's poles. The whole gain is these rows in their
inputs' rows and chains' columns, zero elsewhere. It is computed with numpy's LAPACK
solve and matrix products only: no iterative algorithm, no choice among many solutions,
so every numerically sound library version returns it to rounding.

The poles are given chain by chain, in the order of :func:`decoupled_chains` (chains
ordered by their first state): for eq. (2), 4 for x-theta, 4 for y-phi, 2 for z, 2 for psi.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim_formation.errors import ControlDesignError

#: Entries of A and B below this times their largest magnitude count as zero when the
#: chains are found (linearisations of plant FMUs carry rounding noise).
COUPLING_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Chain:
    """A set of states driven by one input and coupled to no other state.

    Attributes
    ----------
    states : tuple of int
        State indices, increasing.
    input : int
        Index of the one input that drives them.

    """

    states: tuple[int, ...]
    input: int


def decoupled_chains(A: np.ndarray, B: np.ndarray) -> list[Chain]:
    """Split ``dX = A X + B U`` into single-input chains that share nothing.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, shape (n, n).
    B : numpy.ndarray
        Input matrix, shape (n, m).

    Returns
    -------
    list of Chain
        Ordered by their first state.

    Raises
    ------
    ControlDesignError
        If a connected group of states is driven by no input or by more than one (the
        per-axis placement is then not defined; the Tits-Yang method handles it).

    """
    import scipy.sparse.csgraph

    n, m = B.shape
    scale = max(np.abs(A).max(initial=0.0), np.abs(B).max(initial=0.0), 1.0)
    links = np.zeros((n + m, n + m), dtype=bool)  # states 0..n-1, inputs n..n+m-1
    links[:n] = np.hstack([np.abs(A) + np.abs(A.T), np.abs(B)]) > COUPLING_TOLERANCE * scale
    _, labels = scipy.sparse.csgraph.connected_components(links, directed=False)
    chains = []
    for label in dict.fromkeys(labels.tolist()):  # groups by their first node
        nodes = np.flatnonzero(labels == label).tolist()
        states = tuple(i for i in nodes if i < n)
        inputs = [i - n for i in nodes if i >= n]
        if not states:
            continue  # an input that drives nothing: the controllability check names it
        if len(inputs) != 1:
            raise ControlDesignError(
                f"per-axis placement: states {list(states)} are driven by "
                f"{len(inputs)} inputs {inputs}, expected exactly one (the model does not "
                "split into single-input chains; use the 'tits-yang' leader method)")
        chains.append(Chain(states=states, input=inputs[0]))
    return sorted(chains, key=lambda c: c.states[0])


def place_per_axis(A: np.ndarray, B: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """The unique gain that places ``poles`` chain by chain.

    Parameters
    ----------
    A : numpy.ndarray
        State matrix, shape (n, n).
    B : numpy.ndarray
        Input matrix, shape (n, m).
    poles : numpy.ndarray
        Desired poles, shape (n,) complex, chain by chain in the order of
        :func:`decoupled_chains`; each chain's share closed under conjugation.

    Returns
    -------
    numpy.ndarray
        Gain K, shape (m, n), with ``eig(A - B K)`` the poles.

    Raises
    ------
    ControlDesignError
        If the model does not split into single-input chains, a chain's share of the
        poles is not closed under conjugation, or a chain is not controllable.

    """
    n, m = B.shape
    K = np.zeros((m, n))
    start = 0
    for chain in decoupled_chains(A, B):
        idx = np.array(chain.states)
        share = poles[start:start + idx.size]
        start += idx.size
        K[chain.input, idx] = _ackermann(A[np.ix_(idx, idx)], B[idx, chain.input], share,
                                         states=chain.states)
    return K


def _ackermann(a: np.ndarray, b: np.ndarray, poles: np.ndarray, *,
               states: tuple[int, ...]) -> np.ndarray:
    k = b.size
    if not np.allclose(np.sort_complex(poles), np.sort_complex(poles.conj())):
        raise ControlDesignError(
            f"per-axis placement: the poles {np.round(poles, 6).tolist()} of the chain of "
            f"states {list(states)} are not closed under conjugation (give each chain's "
            "poles in turn, conjugate pairs within one chain)")
    columns = [b]
    for _ in range(k - 1):
        columns.append(a @ columns[-1])
    W = np.column_stack(columns)
    if np.linalg.matrix_rank(W) < k:
        raise ControlDesignError(
            f"per-axis placement: the chain of states {list(states)} is not controllable")
    coefficients = np.real(np.poly(poles))  # monic, highest power first
    p_of_a = np.zeros((k, k))
    for c in coefficients:  # Horner: p(a) = (...((a + c1) a + c2) a ...) + ck
        p_of_a = p_of_a @ a + c * np.eye(k)
    last = np.zeros(k)
    last[-1] = 1.0
    return np.linalg.solve(W.T, last) @ p_of_a
