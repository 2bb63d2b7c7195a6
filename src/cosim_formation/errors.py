"""The package's exception hierarchy.

Every error a user can cause derives from :class:`CosimError`; the command line prints
its message without a traceback. Each class also derives from the built-in type a caller
would expect, so ``except ValueError`` keeps working.
"""


class CosimError(Exception):
    """Base class of every error this package raises on purpose."""


class ExportError(CosimError, RuntimeError):
    """A Modelica model could not be exported to an FMU (parse, front end, C compiler)."""


class FMUError(CosimError, RuntimeError):
    """An FMU could not be loaded, or an FMI call returned an error status."""


class PlantInterfaceError(FMUError, ValueError):
    """An FMU does not offer the plant interface (a name, causality or unit is missing)."""


class DiagramError(CosimError, ValueError):
    """A block diagram is wired wrongly: duplicate names, unwired inputs, loops, mismatches."""


class SimulationError(CosimError, RuntimeError):
    """A co-simulation stopped part way (a block failed, a state diverged)."""


class ControlDesignError(CosimError, ValueError):
    """A control design problem is ill-posed: wrong sizes, not stabilisable, R not definite."""


class ScenarioError(CosimError, ValueError):
    """A scenario or campaign file is invalid: unknown key, wrong type, value out of range."""


class OutputError(CosimError, OSError):
    """An output location cannot be written: wrong kind, read-only, locked by another run."""
