"""The sampled controllers: the leader's pole placement and the followers' LQR-PI.

- ``block.py``: the blocks (the reference) and their linear maps for the compiled loop;
- ``fmu.py``: their FMUs (models of the Modelica library's ``Controllers`` package), the
  parameters a design gives them and how a block's ports are their variables.
"""

from cosim_formation.blocks.controllers.block import (
    FollowerController,
    FollowerControllers,
    LeaderController,
    gain_matrix,
)
from cosim_formation.blocks.controllers.fmu import CONTROLLER_MODELS

__all__ = ["CONTROLLER_MODELS", "FollowerController", "FollowerControllers", "LeaderController",
           "gain_matrix"]
