"""The master algorithm: the block protocol, diagrams, fixed-step stepping and recording.

See :mod:`cosim_formation.master.block` for the protocol every block follows and
:mod:`cosim_formation.master.simulation` for the stepping semantics.
"""

from cosim_formation.master.block import Block, Port
from cosim_formation.master.diagram import Diagram, Endpoint
from cosim_formation.master.recorder import Recorder, Result
from cosim_formation.master.simulation import BlockFailedError, Master, simulate

__all__ = [
    "Block",
    "BlockFailedError",
    "Diagram",
    "Endpoint",
    "Master",
    "Port",
    "Recorder",
    "Result",
    "simulate",
]
