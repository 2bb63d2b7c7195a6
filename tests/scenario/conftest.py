"""Fixtures of the scenario tests: scenario files written from dicts, our linear FMU."""

from __future__ import annotations

from pathlib import Path

import pytest
from scenario_files import to_toml


@pytest.fixture()
def write(tmp_path):
    """Write a dict (or text) as a scenario file; returns its path."""
    counter = iter(range(10_000))

    def _write(data, name=None) -> Path:
        path = tmp_path / (name or f"scenario{next(counter)}.toml")
        path.write_text(data if isinstance(data, str) else to_toml(data), encoding="utf-8")
        return path

    return _write


@pytest.fixture(scope="session")
def linear_fmu(plant_fmus) -> Path:
    return plant_fmus["LinearHover"]
