"""Key paths of a campaign's ``[set]`` and parameters: :mod:`cosim_formation.scenario.keypath`.

The same key paths change a scenario from Python (``LoadedScenario.with_changes``), so
they live with the scenario; this module keeps the campaign's name for them.
"""

from cosim_formation.scenario.keypath import ALL, Part, assign, locate, parse

__all__ = ["ALL", "Part", "assign", "locate", "parse"]
