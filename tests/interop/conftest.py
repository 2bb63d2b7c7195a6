"""FMUs for the interoperability tests, built once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def fmi3_plant_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """FMI 3.0 FMUs of the two paper plants."""
    from cosim_formation.export import build_fmus

    out = tmp_path_factory.mktemp("fmi3_plants")
    return build_fmus(out_dir=out, models=["LinearHover", "Nonlinear"],
                      modelica_dir=REPO / "modelica", fmi_version=3)
