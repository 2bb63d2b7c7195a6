"""Control design and stability analysis of the leader-follower formation.

- :func:`linear_model`: the hover linearisation of paper eq. (2);
- :func:`linear_model_from_plant`: the same 12-state model linearised from a plant FMU;
- :func:`design_leader`, :func:`leader_control`: pole placement and command tracking;
- :func:`design_follower`, :func:`follower_control`: the LQR-PI controller, eq. (21);
- :func:`analyze`: controllability, poles, H-infinity norms (Section III.A).
"""

from cosim_formation.control.analysis import Analysis, analyze, closed_loop_transfers
from cosim_formation.control.follower import (
    FollowerDesign,
    design_follower,
    follower_control,
    riccati_residual,
)
from cosim_formation.control.from_plant import linear_model_from_plant
from cosim_formation.control.leader import (
    LeaderDesign,
    design_leader,
    leader_control,
    leader_from_gain,
)
from cosim_formation.control.models import LinearModel, linear_model
from cosim_formation.control.norms import hinf_norm, matrix_inf_norm, singular_values

__all__ = [
    "Analysis",
    "FollowerDesign",
    "LeaderDesign",
    "LinearModel",
    "analyze",
    "closed_loop_transfers",
    "design_follower",
    "design_leader",
    "follower_control",
    "hinf_norm",
    "leader_control",
    "leader_from_gain",
    "linear_model",
    "linear_model_from_plant",
    "matrix_inf_norm",
    "riccati_residual",
    "singular_values",
]
