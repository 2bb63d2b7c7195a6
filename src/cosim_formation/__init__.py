"""cosim-formation: FMI co-simulation of leader-follower quadcopter formation flight."""

__version__ = "0.1.0"
