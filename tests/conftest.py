"""Fixtures shared by the whole suite."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MODELICA_DIR = REPO / "modelica"


@pytest.fixture(scope="session")
def plant_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Our plant FMUs, built once per test session from ``modelica/``.

    Returns
    -------
    dict of str to Path
        ``{"LinearHover": .../LinearHover.fmu, "Nonlinear": .../Nonlinear.fmu, ...}``
    """
    from cosim_formation.export import build_fmus

    out = tmp_path_factory.mktemp("fmus")
    return build_fmus(out_dir=out, modelica_dir=MODELICA_DIR)


@pytest.fixture(scope="session")
def fmi3_plant_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """FMI 3.0 FMUs of the two paper plants, built once per test session.

    Returns
    -------
    dict of str to Path
        ``{"LinearHover": ..., "Nonlinear": ...}``
    """
    from cosim_formation.export import build_fmus

    out = tmp_path_factory.mktemp("fmi3_plants")
    return build_fmus(out_dir=out, models=["LinearHover", "Nonlinear"],
                      modelica_dir=MODELICA_DIR, fmi_version=3)
