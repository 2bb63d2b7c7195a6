"""Summary metrics and figures of a formation flight.

The figures (and so matplotlib) are imported on first use of ``FIGURES`` or
``write_figures`` (PEP 562): a run without figures never imports matplotlib.
"""

from __future__ import annotations

from typing import Any

from cosim_formation.report.record import FlightRecord
from cosim_formation.report.summary import formation_error, summarize

__all__ = ["FIGURES", "FlightRecord", "formation_error", "summarize", "write_figures"]


def __getattr__(name: str) -> Any:
    if name in ("FIGURES", "write_figures"):
        from cosim_formation.report import figures

        return getattr(figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
