"""Modelica -> FMU export: front end, C code generation, FMI shell, packaging, validation.

:func:`build_fmus` and :func:`plant_models` are imported on first use (PEP 562): the
block FMUs' builder (:mod:`~cosim_formation.export.block_fmu`, which an SSP package
uses) does not pay for the Modelica front end and CasADi's code generation.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["build_fmus", "plant_models"]


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.build"), name)
    globals()[name] = value
    return value
