"""The flight metrics of a run, from every step: :class:`FlightMetrics`.

``observer.py`` is the observer (its ``step``, the plain loop's reference) with its core's
configuration; ``metrics_core.c`` the same in C, advanced by the compiled loop at every
step, so that the summary's numbers do not depend on what was recorded, nor on which loop
ran.
"""

from cosim_formation.metrics.observer import FlightMetrics, Window

__all__ = ["FlightMetrics", "Window"]
