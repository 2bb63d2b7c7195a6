"""What of a scenario the single FMU cannot carry, each refused by its key with the reason.

The single FMU is the compiled loop's Jacobi step over the blocks' C forms
(:mod:`cosim_formation.single.forms`), with the plants' model code compiled in. So:

- ``simulation.algorithm = "gauss-seidel"``: the compiled loop steps Jacobi only;
- ``vehicles[i].plant``: an FMU that this exporter did not build from its Modelica
  library (another tool's, or another version of a model): its code cannot be compiled
  in, and the single FMU loads no FMU of its own; a Model Exchange FMU (which our master
  integrates with scipy, a band no C integrator here reproduces) likewise;
- ``vehicles[i].plant_map`` with gains or offsets: the mapping is Python around the FMU
  (a renaming only is carried: the plant's ports are wired by the FMU's names).

Blocks without a C form are refused by :func:`cosim_formation.single.forms.scenario_form`,
naming the block.
"""

from __future__ import annotations

from pathlib import Path

from cosim_formation.errors import ScenarioError
from cosim_formation.export.modelica_fmus import ModelicaFmus
from cosim_formation.scenario.loader import LoadedScenario


def check_carried(loaded: LoadedScenario, models: ModelicaFmus) -> None:
    """Raise when the single FMU cannot carry the scenario.

    Raises
    ------
    ScenarioError
        Listing every such feature with its key.

    """
    from cosim_formation.fmu.description import load_description

    sc = loaded.scenario
    found = []
    if sc.simulation.algorithm != "jacobi":
        found.append(f"simulation.algorithm: {sc.simulation.algorithm!r}; the single FMU "
                     "steps the compiled loop's Jacobi step (allowed: 'jacobi')")
    for i, vehicle in enumerate(sc.vehicles):
        mapping = vehicle.mapping()
        if mapping is not None and not mapping.identity:
            found.append(f"vehicles[{i}].plant_map: its gains and offsets are applied in "
                         "Python around the FMU; the single FMU carries a map that only "
                         "renames")
        path = Path(loaded.plants[vehicle.name])
        md = load_description(str(path))
        if md.coSimulation is None:
            found.append(f"vehicles[{i}].plant: {path.name} is a Model Exchange FMU (our "
                         "master integrates it with scipy's solver, whose band no C "
                         "integrator here reproduces); the single FMU carries plants built "
                         "by cosim-formation build-fmus")
        elif models.model_of(path) is None:
            tool = md.generationTool or "an unnamed tool"
            found.append(f"vehicles[{i}].plant: {path.name} (made by {tool}) is not a model "
                         "of this package's Modelica library as build-fmus builds it, so "
                         "its code cannot be compiled into the single FMU (fly it with "
                         "export-ssp, which carries it as it is)")
    if found:
        raise ScenarioError(f"{loaded.path}: the single FMU cannot carry this scenario:\n"
                            + "\n".join(f"  {p}" for p in found))
