"""Swap plant FMUs and the design method of a loaded scenario; check every plant up front.

``cosim-formation run SCENARIO --plant follower1=PATH --design from-plant`` goes through
:func:`parse_plant_options`, :func:`with_plants`, :func:`with_design` and
:func:`check_plants`: any FMU that offers the plant interface (docs/export.md) may replace a
vehicle's plant, whatever tool made it; one that does not is refused before the run, the
message naming the vehicle, the file, what is missing and what the FMU offers.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.resources import find_fmu, missing_fmu, suggest
from cosim_formation.scenario import keypath
from cosim_formation.scenario.loader import LoadedScenario, validate

if TYPE_CHECKING:
    from fmpy.model_description import ModelDescription

    from cosim_formation.fmu.plant_map import PlantMap


def parse_plant_options(options: Sequence[str]) -> dict[str, str]:
    """``["follower1=HighFidelity.fmu", ...]`` -> ``{"follower1": "HighFidelity.fmu"}``.

    Raises
    ------
    ScenarioError
        An option is not ``VEHICLE=PATH`` or names a vehicle twice.

    """
    plants: dict[str, str] = {}
    for option in options:
        name, sep, path = (part.strip() for part in option.partition("="))
        if not sep or not name or not path:
            raise ScenarioError(f"--plant {option!r}: expected VEHICLE=PATH, e.g. "
                                "follower1=fmus/HighFidelity.fmu")
        if name in plants:
            raise ScenarioError(f"--plant {option!r}: vehicle {name!r} is given twice")
        plants[name] = path
    return plants


def parse_plant_maps(options: Sequence[str]) -> dict[str, dict]:
    """``["follower1=aero.toml"]`` -> ``{"follower1": {...the TOML table...}}``.

    The file holds a plant mapping (:mod:`cosim_formation.fmu.plant_map`): a
    ``[variables]`` table and an optional ``absent`` list.

    Raises
    ------
    ScenarioError
        An option is not ``NAME=FILE``, the file is missing or not a valid mapping.

    """
    import tomllib

    from cosim_formation.fmu.plant_map import PlantMap

    maps: dict[str, dict] = {}
    for option in options:
        name, sep, path = (part.strip() for part in option.partition("="))
        if not sep or not name or not path:
            raise ScenarioError(f"--plant-map {option!r}: expected NAME=FILE.toml")
        try:
            table = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ScenarioError(f"--plant-map {option!r}: {exc}") from exc
        try:
            PlantMap.from_table(table, where=f"--plant-map {path}")
        except CosimError as exc:
            raise ScenarioError(str(exc)) from exc
        maps[name] = table
    return maps


def with_plants(loaded: LoadedScenario, plants: Mapping[str, str | os.PathLike[str]], *,
                fmu_dirs: Sequence[str | os.PathLike[str]] | None = None,
                maps: Mapping[str, dict] | None = None) -> LoadedScenario:
    """The scenario with other plant FMUs for the named vehicles.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    plants : mapping of str to path-like
        Vehicle name -> FMU file, looked for as every command looks
        (:func:`cosim_formation.resources.fmu_candidates`): relative to the scenario's
        folder, then to the working folder; a bare file name also in ``fmu_dirs``.
    fmu_dirs : sequence of path-like, optional
        :func:`~cosim_formation.resources.default_fmu_dirs` when omitted.
    maps : mapping of str to dict, optional
        Vehicle name -> the plant mapping of its new plant (:func:`parse_plant_maps`);
        a swapped plant without one has none.

    Returns
    -------
    LoadedScenario
        A copy; ``vehicles[i].plant`` and ``plants`` name the new files.

    Raises
    ------
    ScenarioError
        Listing every unknown vehicle and every file not found.

    """
    sc = loaded.scenario
    names = [v.name for v in sc.vehicles]
    problems, found = [], {}
    for name, path in plants.items():
        if name not in names:
            problems.append(f"--plant {name}={path}: no vehicle {name!r} in "
                            f"{loaded.path}{suggest(name, names)} (vehicles: {names})")
            continue
        resolved = find_fmu(path, folder=loaded.path.parent, fmu_dirs=fmu_dirs)
        if resolved is None:
            problems.append(missing_fmu(path, folder=loaded.path.parent, fmu_dirs=fmu_dirs,
                                        what=f"--plant {name}={path}"))
            continue
        found[name] = resolved
    maps = dict(maps or {})
    problems += [f"--plant-map {name}=...: no --plant for vehicle {name!r}"
                 for name in maps if name not in plants]
    if problems:
        raise ScenarioError("\n".join(problems))
    vehicles = [v.model_copy(update={"plant": str(found[v.name]),
                                     "plant_map": maps.get(v.name)})
                if v.name in found else v for v in sc.vehicles]
    return dataclasses.replace(loaded, scenario=sc.model_copy(update={"vehicles": vehicles}),
                               plants={**loaded.plants, **found})


def with_design(loaded: LoadedScenario, method: str | None) -> LoadedScenario:
    """The scenario with ``[design] method`` = ``method`` (``paper``, ``from-plant``; None: kept).

    Raises
    ------
    ScenarioError
        An unknown method.

    """
    from cosim_formation.scenario.design_models import METHODS

    if method is not None and method not in METHODS:
        raise ScenarioError(f"--design {method!r}: allowed {list(METHODS)}")
    return with_options(loaded, {"--design": ("design.method", method)})


def with_timing(loaded: LoadedScenario, *, stop_time: float | None = None,
                settle_time: float | None = None) -> LoadedScenario:
    """The scenario flown up to ``stop_time`` and/or with its statistics from ``settle_time``.

    Both in s; None keeps the scenario's. The result is validated again as a whole.

    Raises
    ------
    ScenarioError
        The changed scenario is invalid (not a whole number of steps, a settle time
        after the end: the message then names ``--settle-time``).

    """
    try:
        return with_options(loaded, {
            "--stop-time": ("simulation.stop_time", stop_time),
            "--settle-time": ("report.settle_time", settle_time)})
    except ScenarioError as exc:
        if "report.settle_time" in str(exc) and settle_time is None:
            raise ScenarioError(f"{exc} (the statistics start at report.settle_time: give "
                                "--settle-time S, at most the stop time, to start them "
                                "earlier)") from None
        raise


def with_options(loaded: LoadedScenario, options: dict[str, tuple[str, Any]]
                 ) -> LoadedScenario:
    """The scenario with each option's key set to its value (None: kept), validated again.

    ``options``: option -> (key path, value), e.g. ``{"--isolation":
    ("simulation.isolation", "all")}``; the messages name the options given.

    Raises
    ------
    ScenarioError
        The changed scenario is invalid.

    """
    given = {option: kv for option, kv in options.items() if kv[1] is not None}
    if not given:
        return loaded
    data = loaded.scenario.model_dump(mode="python", exclude_none=True)
    for key, value in given.values():
        keypath.assign(data, key, float(value) if isinstance(value, int | float) else value)
    words = " ".join(f"{o} {v:g}" if isinstance(v, int | float) else f"{o} {v}"
                     for o, (_, v) in given.items())
    scenario = validate(data, source=f"{loaded.path} with {words}")
    return dataclasses.replace(loaded, scenario=scenario)


def check_plants(loaded: LoadedScenario) -> None:
    """Check that every vehicle's plant FMU offers the plant interface; load no binary.

    Only each FMU's ``modelDescription.xml`` is read.

    Raises
    ------
    ScenarioError
        Listing every refused plant: the vehicle, its key, the file, what is missing or
        wrong and what the FMU offers.

    """
    from cosim_formation.fmu.description import load_description  # fmu/ imports fmpy
    from cosim_formation.fmu.plant import check_plant_interface

    problems = []
    for i, vehicle in enumerate(loaded.scenario.vehicles):
        path = loaded.plants[vehicle.name]
        where = f"vehicles[{i}].plant: vehicle {vehicle.name!r}: plant {str(path)!r}"
        try:
            md = load_description(path)
            check_plant_interface(md, where=where, mapping=vehicle.mapping(), source=str(path))
        except CosimError as exc:
            problems.append(str(exc) if str(exc).startswith(where) else f"{where}: {exc}")
            continue
        feedthrough = direct_feedthrough(md, vehicle.mapping())
        if feedthrough:
            problems.append(
                f"{where}: {md.modelName}: the outputs are the plant's states and must not "
                f"depend directly on its inputs, but {'; '.join(feedthrough)} (declare "
                'dependencies="" on them in ModelStructure/Outputs)')
    if len(problems) == 1:
        raise ScenarioError(f"{loaded.path}: {problems[0]}")
    if problems:
        lines = "\n".join(f"  {p}" for p in problems)
        raise ScenarioError(f"{loaded.path}: {len(problems)} plants refused:\n{lines}")


def direct_feedthrough(md: ModelDescription, mapping: PlantMap | None = None) -> list[str]:
    """The interface outputs that may depend directly on an input, each with why.

    FMI 2.0 and 3.0: an output without a ``dependencies`` attribute depends on every
    input. Such a plant would close an algebraic loop with its controller. ``mapping``
    (a :class:`~cosim_formation.fmu.plant_map.PlantMap`) gives the FMU's own names.
    """
    from cosim_formation.fmu.plant import OUTPUTS
    from cosim_formation.fmu.plant_map import PlantMap

    mapping = mapping or PlantMap()
    outputs = {mapping.fmu_name(n) for n in OUTPUTS}
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    found = []
    undeclared = []
    for unknown in md.outputs:
        name = unknown.variable.name
        if name not in outputs:
            continue
        if unknown.dependencies is None:
            undeclared.append(name)
            continue
        direct = sorted(d.name for d in unknown.dependencies if d.name in inputs)
        if direct:
            found.append(f"{name!r} depends on {direct}")
    if undeclared:
        found.insert(0, f"{undeclared} declare no dependencies (FMI: every input)")
    return found
