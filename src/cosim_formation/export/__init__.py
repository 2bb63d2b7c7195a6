"""Modelica -> FMU export: front end, C code generation, FMI shell, packaging, validation."""

from cosim_formation.export.build import build_fmus, plant_models

__all__ = ["build_fmus", "plant_models"]
