"""The blocks of the formation diagram (paper Fig. 3), one folder or module per kind.

Command generator, formation geometry, the leader's and the followers' controllers,
input and output disturbances, the communication channel, the motor mixer of eq. (22),
the delay-compensation prediction and the measurement noise. Each follows the block
protocol of :mod:`cosim_formation.master.block`; a kind with a C core keeps its Python
(the reference), its C and its core's configuration in one folder (``mixer/``,
``channel/``, ``sources/``, ``prediction/``, ``noise/``; the controllers, whose C forms
are linear maps, in ``controllers/``).
"""

from cosim_formation.blocks.channel import Channel, Link, Stream, delay_steps
from cosim_formation.blocks.controllers import (
    FollowerController,
    FollowerControllers,
    LeaderController,
)
from cosim_formation.blocks.mixer import MotorMixer, mix
from cosim_formation.blocks.sources import (
    CommandGenerator,
    CommandStream,
    Constant,
    FormationGeometry,
    InputDisturbance,
    OutputDisturbance,
    Ramp,
    Sine,
    Step,
    TimeFunction,
    Waypoints,
)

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
