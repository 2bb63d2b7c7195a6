"""The source blocks: command, command stream, constant, formation geometry, disturbances.

Each writes outputs that are functions of time (and, for the disturbances, of its inputs
at the same instant). One folder holds all that they are:

- the Python blocks, the reference: :mod:`~.command` (command generator, command stream,
  constant), :mod:`~.formation` (formation geometry), :mod:`~.disturbance` (input and
  output disturbances), on the time functions of :mod:`~.timefunctions`;
- their one C core, ``source_core.c`` on ``timefn_core.c`` (the time functions in C, the
  same arithmetic in the same order), compiled into the compiled step loop and into the
  source FMUs alike: :mod:`~.spec` its configurations, :mod:`~.layout` how time functions
  sit in it, :mod:`~.parameters` the values that make it a given block and each block's
  core.
"""

from cosim_formation.blocks.sources.command import CommandGenerator, CommandStream, Constant
from cosim_formation.blocks.sources.disturbance import InputDisturbance, OutputDisturbance
from cosim_formation.blocks.sources.formation import FormationGeometry, formation_schedule
from cosim_formation.blocks.sources.timefunctions import Ramp, Sine, Step, TimeFunction, Waypoints

__all__ = [
    "CommandGenerator",
    "CommandStream",
    "Constant",
    "FormationGeometry",
    "InputDisturbance",
    "OutputDisturbance",
    "Ramp",
    "Sine",
    "Step",
    "TimeFunction",
    "Waypoints",
    "formation_schedule",
]
