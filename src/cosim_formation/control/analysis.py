"""Stability analysis of the leader-follower design (paper Section III.A).

:func:`analyze` designs the leader and a follower and collects, as plain data:
controllability of the follower (the paper's matrix P), the leader's poles against the
desired ones (for the designed gain and for the Appendix's printed gain), the augmented
closed loop's poles (Definition 1), the H-infinity norms of the closed-loop transfers
(Proposition 2) and the infinity norms of G_L and K (Proposition 1).

The paper's -18.4 dB is the transfer of Proposition 2, ``(A~ - B~ K, B~, C~, 0)``: from
an input added to the follower's control U (equivalently, in the differentiated
coordinates of eq. 13, from v = dU/dt) to the tracking error dY = Y_F - Y_L.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cosim_formation.control import paper
from cosim_formation.control.follower import FollowerDesign, design_follower, riccati_residual
from cosim_formation.control.leader import (
    DEFAULT_LEADER_METHOD,
    LeaderDesign,
    design_leader,
    leader_from_gain,
)
from cosim_formation.control.models import LinearModel, linear_model
from cosim_formation.control.norms import HinfNorm, hinf_norm, matrix_inf_norm
from cosim_formation.control.properties import controllability_rank, is_hurwitz, pole_errors
from cosim_formation.errors import ControlDesignError


@dataclass(frozen=True)
class Transfer:
    """One input-output transfer of a state-space system.

    Attributes
    ----------
    name : str
        Short name, ``"inputs -> outputs"``.
    description : str
        What the inputs and outputs are.
    A, B, C, D : numpy.ndarray
        State-space matrices, shapes (n, n), (n, m), (p, n), (p, m).

    """

    name: str
    description: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def hinf(self) -> HinfNorm:
        """H-infinity norm and peak frequency of this transfer."""
        return hinf_norm(self.A, self.B, self.C, self.D)


#: Name of the transfer that the paper's Proposition 2 and its -18.4 dB describe.
PAPER_TRANSFER = "U -> dY"


def closed_loop_transfers(design: FollowerDesign) -> dict[str, Transfer]:
    """List candidate transfers of the augmented closed loop ``A~_cl = A~ - B~ K``.

    Parameters
    ----------
    design : FollowerDesign
        The follower controller.

    Returns
    -------
    dict of str to Transfer
        Keys ``"U -> dY"`` (Proposition 2: (A~_cl, B~, C~, 0)), ``"r -> dY"``,
        ``"r -> e_y"``, ``"U -> e_y"`` and ``"[U, r] -> dY"``.

    """
    aug, A_cl = design.augmented, design.A_cl
    e_y = np.eye(aug.size)[: aug.n_outputs]
    both = np.hstack([aug.B, aug.B_r])
    table = {
        "U -> dY": (aug.B, aug.C, "input added to the follower's U (or v = dU/dt, eq. 13) "
                    "to the tracking error dY = Y_F - Y_L (Proposition 2)"),
        "r -> dY": (aug.B_r, aug.C, "leader command r to the tracking error dY"),
        "r -> e_y": (aug.B_r, e_y, "leader command r to the integrated error e_y"),
        "U -> e_y": (aug.B, e_y, "input added to U to the integrated error e_y"),
        "[U, r] -> dY": (both, aug.C, "U disturbance and command r together to dY"),
    }
    return {
        name: Transfer(name=name, description=text, A=A_cl, B=B, C=C,
                       D=np.zeros((C.shape[0], B.shape[1])))
        for name, (B, C, text) in table.items()
    }


def open_loop_transfer(design: FollowerDesign) -> Transfer:
    """Return the open-loop augmented system G~ = (A~, B~, C~, 0) of eq. (12), U -> dY."""
    aug = design.augmented
    return Transfer(name="U -> dY (open loop)", description="open-loop G~ of eq. (12)",
                    A=aug.A, B=aug.B, C=aug.C, D=np.zeros((aug.n_outputs, aug.B.shape[1])))


def leader_transfer(leader: LeaderDesign) -> Transfer:
    """Return the leader's reference model G_L = (A_L, B_L, C_L, 0), eq. (3), r -> Y_L."""
    p = leader.C.shape[0]
    return Transfer(name="r -> Y_L", description="leader reference model G_L, eq. (3)",
                    A=leader.A_cl, B=leader.B_r, C=leader.C, D=np.zeros((p, p)))


@dataclass(frozen=True)
class Analysis:
    """The result of :func:`analyze`; :meth:`to_dict` gives the analysis.json content."""

    leader: LeaderDesign
    appendix_leader: LeaderDesign
    follower: FollowerDesign
    leader_norm: HinfNorm
    closed_loop_norms: dict[str, HinfNorm] = field(default_factory=dict)

    @property
    def paper_norm(self) -> HinfNorm:
        """H-infinity norm of the transfer the paper reports (Proposition 2)."""
        return self.closed_loop_norms[PAPER_TRANSFER]

    def to_dict(self) -> dict:
        """Plain JSON-ready data; poles as [re, im] pairs, frequencies in rad/s."""
        leader, follower, aug = self.leader, self.follower, self.follower.augmented
        desired = leader.desired_poles
        if desired is None:  # analyze() designs the leader by pole placement: never
            raise ControlDesignError("the leader design has no desired poles to compare with")
        errors = pole_errors(leader.poles, desired)
        appendix_errors = pole_errors(self.appendix_leader.poles, desired)
        closed = np.sort_complex(np.linalg.eigvals(follower.A_cl))
        return {
            "leader": {
                "method": leader.method,
                "mass": _mass(leader.model),
                "desired_poles": _pairs(desired),
                "poles": _pairs(leader.poles),
                "pole_error_max": float(errors.max()),
                "gain": leader.K.tolist(),
                "appendix_gain": {
                    "poles": _pairs(self.appendix_leader.poles),
                    "pole_error_max": float(np.max(appendix_errors)),
                    "pole_error_max_relative": float(
                        np.max(appendix_errors / np.abs(desired))),
                    "hurwitz": is_hurwitz(self.appendix_leader.A_cl),
                },
                "G_L_hinf_norm": self.leader_norm.norm,
                "G_L_peak_frequency": self.leader_norm.peak_frequency,
            },
            "follower": {
                "mass": _mass(follower.model),
                "controllability_rank": controllability_rank(follower.model.A,
                                                             follower.model.B),
                "n_states": follower.model.n_states,
                "augmented_states": aug.size,
                "augmented_controllability_rank": controllability_rank(aug.A, aug.B),
                "K_inf_norm": matrix_inf_norm(follower.K),
                "K_inf_norm_definition": "max absolute row sum of K (4x27)",
                "riccati_residual": riccati_residual(follower),
                "K_I": follower.K_I.tolist(),
                "K_XF": follower.K_XF.tolist(),
                "K_XL": follower.K_XL.tolist(),
            },
            "closed_loop": {
                "poles": _pairs(closed),
                "hurwitz": bool(np.all(closed.real < 0.0)),
                "max_real_part": float(closed.real.max()),
                "system": PAPER_TRANSFER,
                "system_description": closed_loop_transfers(follower)[PAPER_TRANSFER]
                .description,
                "hinf_norm": self.paper_norm.norm,
                "hinf_norm_db": self.paper_norm.db,
                "peak_frequency": self.paper_norm.peak_frequency,
                "paper_hinf_norm_db": paper.PAPER_HINF_DB,
                "paper_hinf_norm": paper.PAPER_HINF_NORM,
                "candidates": {
                    name: {"hinf_norm": norm.norm, "hinf_norm_db": norm.db,
                           "peak_frequency": norm.peak_frequency}
                    for name, norm in self.closed_loop_norms.items()
                },
            },
        }


def analyze(
    *,
    leader_mass: float = paper.PAPER_LEADER_MASS,
    follower_mass: float = paper.PAPER_FOLLOWER_MASS,
    g: float = paper.PAPER_G,
    leader_method: str = DEFAULT_LEADER_METHOD,
    leader_poles: object = None,
    Q: object = paper.PAPER_Q,
    R: object = paper.PAPER_R,
    leader_model: LinearModel | None = None,
    follower_model: LinearModel | None = None,
) -> Analysis:
    """Design the leader and a follower and analyse the result.

    Parameters
    ----------
    leader_mass, follower_mass : float, optional
        Masses, kg.
    g : float, optional
        Gravitational acceleration, m/s^2.
    leader_method : str, optional
        How the leader's gain is made, see :func:`design_leader`.
    leader_poles : array_like, optional
        Desired leader poles, shape (12,) complex; the paper's for the method when None.
    Q, R : array_like, optional
        LQR-PI weights, shapes (27,) or (27, 27) and (4,) or (4, 4).
    leader_model, follower_model : LinearModel, optional
        The models to design on (e.g. linearised plant FMUs); eq. (2) with the masses and
        ``g`` above when omitted.

    Returns
    -------
    Analysis

    Raises
    ------
    ControlDesignError
        On an ill-posed design (see :func:`design_leader`, :func:`design_follower`).

    """
    if leader_model is None:
        leader_model = linear_model(mass=leader_mass, g=g)
    if follower_model is None:
        follower_model = linear_model(mass=follower_mass, g=g)
    leader = design_leader(leader_model, poles=leader_poles, method=leader_method)
    appendix = leader_from_gain(leader_model, paper.PAPER_LEADER_GAIN)
    follower = design_follower(follower_model, leader, Q=Q, R=R)
    norms = {name: t.hinf() for name, t in closed_loop_transfers(follower).items()}
    return Analysis(leader=leader, appendix_leader=appendix, follower=follower,
                    leader_norm=leader_transfer(leader).hinf(), closed_loop_norms=norms)


def _pairs(poles: np.ndarray) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in np.asarray(poles, dtype=complex)]


def _mass(model: LinearModel) -> float:
    # u1 enters dvz with gain 1/m.
    B = model.B
    return float(1.0 / B[model.state_names.index("vz"), 0])
