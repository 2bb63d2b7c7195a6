"""Fixtures of the report tests: short eventful flights of 3, 10 and 100 followers."""

from __future__ import annotations

from pathlib import Path

import pytest
from eventful import eventful_formation

from cosim_formation.report.events import flight_events
from cosim_formation.scenario.loader import scenario_from_data
from cosim_formation.scenario.run import fly


@pytest.fixture(scope="session")
def flights(plant_fmus, tmp_path_factory):
    """followers -> (loaded scenario, record, events), flown once per test session."""
    folder = tmp_path_factory.mktemp("eventful")
    cache = {}

    def _flight(followers: int):
        if followers not in cache:
            data = eventful_formation(followers, delay=0.1 if followers <= 10 else 0.005)
            loaded = scenario_from_data(data, path=folder / f"v{followers}.toml",
                                        source=f"v{followers}",
                                        fmu_dirs=[Path(plant_fmus["LinearHover"]).parent])
            record, _, _, error = fly(loaded)
            assert error is None
            cache[followers] = (loaded, record, flight_events(loaded.scenario, record))
        return cache[followers]

    return _flight
