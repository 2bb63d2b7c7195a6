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
