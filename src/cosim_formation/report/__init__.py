"""Summary metrics and figures of a formation flight."""

from cosim_formation.report.figures import FIGURES, write_figures
from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import formation_error, summarize

__all__ = ["FIGURES", "FlightRecord", "formation_error", "summarize", "write_figures"]
