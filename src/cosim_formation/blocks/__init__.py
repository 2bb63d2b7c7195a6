"""Python blocks of the formation diagram (paper Fig. 3).

Command generator, formation geometry, the leader's and the followers' controllers,
input and output disturbances, the communication channel and the motor mixer of eq. (22).
Each follows the block protocol of :mod:`cosim_formation.master.block`.
"""

from cosim_formation.blocks.channel import Channel, Link, Stream, delay_steps
from cosim_formation.blocks.command import CommandGenerator, CommandStream, Constant
from cosim_formation.blocks.controllers import (
    FollowerController,
    FollowerControllers,
    LeaderController,
)
from cosim_formation.blocks.disturbance import InputDisturbance, OutputDisturbance
from cosim_formation.blocks.formation import FormationGeometry
from cosim_formation.blocks.mixer import MotorMixer, mix
from cosim_formation.blocks.timefunctions import Ramp, Sine, Step, TimeFunction, Waypoints

__all__ = [
    "Channel",
    "CommandGenerator",
    "CommandStream",
    "Constant",
    "FollowerController",
    "FollowerControllers",
    "FormationGeometry",
    "InputDisturbance",
    "LeaderController",
    "Link",
    "MotorMixer",
    "OutputDisturbance",
    "Ramp",
    "Sine",
    "Step",
    "Stream",
    "TimeFunction",
    "Waypoints",
    "delay_steps",
    "mix",
]
