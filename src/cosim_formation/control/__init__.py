"""Control design and stability analysis of the leader-follower formation.

- :func:`linear_model`: the hover linearisation of paper eq. (2);
- :func:`linear_model_from_plant`: the same 12-state model linearised from a plant FMU;
- :func:`design_leader`, :func:`leader_control`: pole placement and command tracking;
- :func:`design_follower`, :func:`follower_control`: the LQR-PI controller, eq. (21);
- :func:`analyze`: controllability, poles, H-infinity norms (Section III.A).

Everything is imported on first use (PEP 562): ``import cosim_formation.control`` costs
nothing, and python-control and scipy are imported only by the functions that design or
analyse.
"""

from __future__ import annotations

import importlib
from typing import Any

#: public name -> module of this package that defines it
_WHERE = {
    "Analysis": "analysis", "analyze": "analysis", "closed_loop_transfers": "analysis",
    "FollowerDesign": "follower", "design_follower": "follower",
    "follower_control": "follower", "riccati_residual": "follower",
    "linear_model_from_plant": "from_plant",
    "LeaderDesign": "leader", "design_leader": "leader", "leader_control": "leader",
    "leader_from_gain": "leader",
    "LinearModel": "models", "linear_model": "models",
    "hinf_norm": "norms", "matrix_inf_norm": "norms", "singular_values": "norms",
}
#: the public names are the table's, in sorted order
__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])
