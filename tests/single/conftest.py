"""Scenario FMUs of the shipped scenarios, each built once per test session.

The scenarios fly with their events 20 times earlier and a stop time of 5 s
(``short_flights``), so that a short flight passes every one of them; the FMU carries
the same blocks and code paths as for the whole flight. ``COSIM_FMU_FULL=1`` flies every
shipped scenario for its whole stop time instead, and rebuilds every FMU from its sources.
"""

from __future__ import annotations

import pytest
from single_support import REPO, scenario_data

from cosim_formation.scenario.loader import scenario_from_data


@pytest.fixture(scope="session")
def load_data(plant_fmus):
    """``load_data(data, name)``: a scenario of that content on the session's plant FMUs."""
    def load(data: dict, name: str):
        where = REPO / "scenarios" / f"{name}.toml"
        return scenario_from_data(data, path=where, source=where.name,
                                  fmu_dirs=[plant_fmus["LinearHover"].parent])

    return load


@pytest.fixture(scope="session")
def scenario_fmus(tmp_path_factory, load_data, modelica_fmus):
    """``scenario_fmus(name, version)`` -> (loaded scenario, its FMU), built once each."""
    from cosim_formation.single.build import build_scenario_fmu

    folder = tmp_path_factory.mktemp("scenario_fmus")
    built: dict[tuple[str, int], tuple] = {}

    def get(name: str, version: int):
        if (name, version) not in built:
            loaded = load_data(scenario_data(REPO / "scenarios" / f"{name}.toml"), name)
            fmu = build_scenario_fmu(loaded, folder / f"{name}-{version}.fmu",
                                     fmi_version=version, models=modelica_fmus)
            built[name, version] = (loaded, fmu)
        return built[name, version]

    return get


@pytest.fixture(scope="session")
def records():
    """``records(name, loaded)``: our master's record of a scenario, flown once each."""
    from single_support import master_record

    flown: dict[str, object] = {}

    def get(name: str, loaded):
        if name not in flown:
            flown[name] = master_record(loaded)
        return flown[name]

    return get
