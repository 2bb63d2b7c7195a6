"""What of a scenario an SSP package of the formation can carry, and what it refuses.

The package of :mod:`cosim_formation.ssp.system` holds every block of the scenario's
diagram as an FMU: plants, controllers, the channel (every link: delays in whole steps,
down windows, seeded loss, rates, relay), the command generator, the formation geometry
with its switches, the disturbances, the mixer, the measurement noise, the command stream
and the prediction blocks of delay compensation.
What it refuses, each naming its key:

- ``vehicles[i].tolerance`` (said by the plant kind): SSP cannot pass an integrator
  tolerance to an FMU's setup;
- ``vehicles[i].plant_map``: the package wires a plant by the plant interface's names
  (a map's renaming and scaling are not connections);
- ``simulation.algorithm = "gauss-seidel"``: an SSP master such as ECOS exchanges values
  only between steps, as our Jacobi master does;
- a block kind registered in :mod:`cosim_formation.scenario.kinds` that the package does
  not carry (each kind says what of it the SSP cannot reproduce).
"""

from __future__ import annotations

from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import schema
from cosim_formation.scenario.kinds import KINDS
from cosim_formation.scenario.loader import LoadedScenario


def ssp_problems(scenario: schema.Scenario) -> list[str]:
    """Every feature of ``scenario`` an SSP package cannot reproduce, one line each.

    Returns
    -------
    list of str
        ``"key: what it is; what the SSP allows"`` lines, empty when the scenario fits.

    """
    problems = []
    for kind in KINDS:  # what each registered block kind says the SSP cannot carry of it
        if kind.ssp_problems is None:
            problems.append(f"every vehicle has a {kind.name!r} block; the SSP package "
                            "carries none")
        else:
            problems += kind.ssp_problems(scenario)
    problems += [f"vehicles[{i}].plant_map: the package wires the plant by the plant "
                 "interface's names (u1..u4, x..dphi); leave the map out"
                 for i, v in enumerate(scenario.vehicles) if v.plant_map is not None]
    if scenario.simulation.algorithm != "jacobi":
        problems.append(f"simulation.algorithm: {scenario.simulation.algorithm!r}; an SSP "
                        "master exchanges values only between steps (allowed: 'jacobi')")
    return problems


def check_expressible(loaded: LoadedScenario) -> None:
    """Raise when the scenario has a feature an SSP package cannot reproduce.

    Raises
    ------
    ScenarioError
        Listing every such feature with its key.

    """
    problems = ssp_problems(loaded.scenario)
    if problems:
        raise ScenarioError(f"{loaded.path}: an SSP package cannot reproduce this scenario:\n"
                            + "\n".join(f"  {p}" for p in problems))
