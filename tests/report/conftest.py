"""Fixtures of the report tests: short eventful flights of 3, 10 and 100 followers."""

from __future__ import annotations

from pathlib import Path

import pytest
from eventful import eventful_formation

from cosim_formation.report.events import flight_events
from cosim_formation.scenario.flying import fly_run
from cosim_formation.scenario.loader import scenario_from_data


@pytest.fixture(scope="session")
def flown(plant_fmus, tmp_path_factory):
    """followers -> (loaded scenario, Flown), flown once per test session."""
    folder = tmp_path_factory.mktemp("eventful")
    cache = {}

    def _flown(followers: int):
        if followers not in cache:
            data = eventful_formation(followers, delay=0.1 if followers <= 10 else 0.005)
            loaded = scenario_from_data(data, path=folder / f"v{followers}.toml",
                                        source=f"v{followers}",
                                        fmu_dirs=[Path(plant_fmus["LinearHover"]).parent])
            result = fly_run(loaded)
            assert result.error is None
            cache[followers] = (loaded, result)
        return cache[followers]

    return _flown


@pytest.fixture(scope="session")
def flights(flown):
    """followers -> (loaded scenario, record, events)."""
    def _flight(followers: int):
        loaded, result = flown(followers)
        return loaded, result.record, flight_events(loaded.scenario, result.record,
                                                    result.metrics["relay"])

    return _flight
