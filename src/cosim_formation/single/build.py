"""Build the whole scenario as one FMI 2.0 or 3.0 Co-Simulation FMU.

:func:`build_scenario_fmu` checks what the FMU cannot carry
(:mod:`cosim_formation.single.carry`), builds the scenario's diagram, derives its C forms
(:mod:`cosim_formation.single.forms`), generates the C of its units and set-up
(:mod:`cosim_formation.single.codegen`) and hands the scenario, as a core of its own, to
the block FMUs' builder (:func:`cosim_formation.export.block_fmu.build_block_fmu`): the
discrete blocks' FMI interfaces, its C sources in ``sources/`` (with
``buildDescription.xml`` for FMI 3.0, the ``SourceFiles`` list for FMI 2.0), compiled,
validated by fmpy and written whole or not at all.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from cosim_formation.export.modelica_fmus import ModelicaFmus
from cosim_formation.scenario.loader import LoadedScenario
from cosim_formation.single.carry import check_carried
from cosim_formation.single.forms import ScenarioForm, scenario_form

#: how many fixed values the description lists in full, per kind
FIXED_LISTED = 200


def model_identifier(stem: str) -> str:
    """A C identifier for a scenario's FMU: ``paper-table1`` -> ``paper_table1``."""
    name = re.sub(r"\W", "_", stem, flags=re.ASCII) or "scenario"
    return name if not name[0].isdigit() else f"scenario_{name}"


def describe(loaded: LoadedScenario, form: ScenarioForm) -> str:
    """The model description's ``description``: the scenario and what the export fixed."""
    sc = loaded.scenario
    vehicles = ", ".join(f"{v.name} ({v.role}, {Path(v.plant).name})" for v in sc.vehicles)
    links = ", ".join(f"{k.sender}->{k.receiver}" for k in sc.links) or "none"
    fixed = "; ".join(f"{name} = {value!r}" for name, value in form.fixed[:FIXED_LISTED])
    more = len(form.fixed) - FIXED_LISTED
    if more > 0:
        fixed += f"; and {more} more"
    title = sc.title or loaded.path.stem
    return (f"{title}: the whole scenario {loaded.path.name} as one FMU (cosim-formation "
            f"export-fmu), stepped in its diagram's order by the compiled loop's Jacobi "
            f"step h = {form.step!r} s. Fixed at export (the structure): the vehicles "
            f"{vehicles}; the links {links}; the blocks and their wiring; the terms of "
            f"every time function and the rows of the formation schedule; {fixed}. "
            "Parameters: every other value, with the scenario's as defaults. Outputs: the "
            "scenario's signals (vehicle.signal).")


def build_scenario_fmu(loaded: LoadedScenario, target: str | Path, *, fmi_version: int = 2,
                       models: ModelicaFmus | None = None) -> Path:
    """Write the scenario as one Co-Simulation FMU.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    target : path-like
        The ``.fmu`` to write: whole and valid, or not at all.
    fmi_version : {2, 3}
        FMI 2.0 or 3.0.
    models : ModelicaFmus, optional
        Tells which plant FMUs are the library's models, and gives their model code
        (a new one on the library found by default).

    Returns
    -------
    Path
        ``target``.

    Raises
    ------
    ScenarioError
        A feature the single FMU cannot carry, by its key.
    ExportError
        A block without a C form, a compiler failure, an FMU fmpy finds invalid.

    """
    from cosim_formation.export.block_fmu import build_block_fmu, check_fmi_version
    from cosim_formation.scenario.builder import build
    from cosim_formation.single.codegen import scenario_spec, sources

    version = check_fmi_version(fmi_version)
    own = models is None
    models = models or ModelicaFmus()
    try:
        check_carried(loaded, models)
        sc = loaded.scenario
        flight = build(loaded)
        form = scenario_form(flight, step=sc.simulation.step, plants=models.model_in,
                             recorded=sc.simulation.record)
        generated = sources(form, token=f"scenario {loaded.path.stem}")
        with tempfile.TemporaryDirectory(prefix="cosim-scenario-") as tmp:
            files: dict[str, Path] = {}
            for name, content in generated.files.items():
                if isinstance(content, Path):
                    files[name] = content
                else:
                    files[name] = Path(tmp) / name
                    files[name].write_text(content, encoding="utf-8")
            spec = scenario_spec(form, identifier=model_identifier(loaded.path.stem),
                                 description=describe(loaded, form),
                                 stop_time=sc.simulation.stop_time, files=files,
                                 compiled=generated.compiled)
            return build_block_fmu(spec, Path(target), fmi_version=version,
                                   what=f"scenario FMU of {loaded.path.name}")
    finally:
        if own:
            models.close()
