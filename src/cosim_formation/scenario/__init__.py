"""Scenarios: the schema, loading and validation, the builder of the diagram, the runner.

:func:`load_scenario` reads and validates a TOML file; :func:`build` turns it into the
diagram of the paper's Fig. 3; :func:`run_scenario` flies it and writes the results.
"""

from cosim_formation.scenario.builder import Flight, build
from cosim_formation.scenario.loader import LoadedScenario, load_scenario
from cosim_formation.scenario.run import Outcome, fly, run_scenario
from cosim_formation.scenario.schema import Scenario

__all__ = [
    "Flight",
    "LoadedScenario",
    "Outcome",
    "Scenario",
    "build",
    "fly",
    "load_scenario",
    "run_scenario",
]
