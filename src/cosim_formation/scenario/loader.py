"""Load a scenario file: read the TOML, validate it whole, find the plant FMUs.

Every problem is reported at once, one per line, each naming the file, the key (written
``vehicles[0].mass``) and what is allowed; see :class:`~cosim_formation.errors.ScenarioError`.
Plant FMU paths are looked up relative to the scenario file, then in the FMU folders
given (by default ``./fmus`` and the ``fmus/`` folder of this source tree).
"""

from __future__ import annotations

import os
import re
import tomllib
import types
import typing
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from cosim_formation.errors import ScenarioError
from cosim_formation.resources import (
    CAMPAIGN,
    file_kind,
    find_fmu,
    missing_fmu,
    resolve_scenario,
    suggest,
)
from cosim_formation.scenario.kinds import record_problems
from cosim_formation.scenario.schema import Scenario

TableT = TypeVar("TableT", bound=BaseModel)

#: the discriminator values of the command terms (they appear in pydantic's error paths)
_TAGS = frozenset({"step", "ramp", "sine", "waypoints"})
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_TYPE_WORDS = frozenset({"float", "int", "str", "bool", "list", "dict", "none", "tuple"})
#: pydantic's error type -> what was expected (the campaign loader says the same)
EXPECTED = {
    "float_type": "expected a number", "float_parsing": "expected a number",
    "int_type": "expected a whole number", "int_from_float": "expected a whole number",
    "string_type": "expected a string", "list_type": "expected a list",
    "dict_type": "expected a table", "model_type": "expected a table",
    "model_attributes_type": "expected a table", "bool_type": "expected true or false",
    "finite_number": "expected a finite number",
    "union_tag_not_found": "expected a table with kind = 'step', 'ramp', 'sine' or "
                           "'waypoints'",
}


@dataclass(frozen=True)
class LoadedScenario:
    """A validated scenario and where its files are.

    Attributes
    ----------
    path : Path
        The scenario file.
    scenario : Scenario
        The validated content.
    plants : dict of str to Path
        Each vehicle's plant FMU, resolved.

    """

    path: Path
    scenario: Scenario
    plants: dict[str, Path] = field(default_factory=dict)

    def with_changes(self, changes: Mapping[str, Any] | None = None, /,
                     **tables: Any) -> LoadedScenario:
        """A new scenario with some values changed, validated whole (this one is kept).

        Parameters
        ----------
        changes : mapping of str to Any, optional
            Key path -> new value, the key paths of a campaign
            (:mod:`cosim_formation.scenario.keypath`): ``"simulation.stop_time"``,
            ``"vehicles[follower1].mass"``, ``"links[*].loss"``.
        **tables
            Top-level key -> value: a table (dict) is merged into the scenario's table
            (``simulation={"stop_time": 40.0}``), anything else replaces the key
            (``title="short"``).

        Returns
        -------
        LoadedScenario
            The changed scenario; its plant FMUs found again (a changed ``plant`` as the
            loader finds one, relative to this scenario's folder).

        Raises
        ------
        ScenarioError
            A key path that names nothing, or a changed scenario that is invalid: every
            problem, each with its key.

        """
        from cosim_formation.scenario import keypath

        changes = changes or {}
        words = [*(f"{k} = {v!r}" for k, v in changes.items()), *(f"{k}=..." for k in tables)]
        source = f"{self.path} with {', '.join(words) or 'no change'}"
        data = flown_data(self)  # the plants found already stay found
        for key, value in tables.items():
            if isinstance(value, Mapping) and isinstance(data.get(key), dict):
                data[key] = {**data[key], **value}
            else:
                data[key] = value
        for key, value in changes.items():
            try:
                keypath.assign(data, key, value)
            except ScenarioError as exc:
                raise ScenarioError(f"{source}: {exc}") from None
        return scenario_from_data(data, path=self.path, source=source)


def flown_data(loaded: LoadedScenario) -> dict[str, Any]:
    """The scenario as it flies, as parsed-TOML data: each plant by its resolved path."""
    data = loaded.scenario.model_dump(mode="python", exclude_none=True)
    for vehicle in data["vehicles"]:
        if vehicle["name"] in loaded.plants:
            vehicle["plant"] = str(loaded.plants[vehicle["name"]])
    return data


def read_toml(path: Path) -> dict[str, Any]:
    """Read and parse a TOML file.

    Raises
    ------
    ScenarioError
        When the file cannot be read, is not UTF-8 or is not valid TOML.

    """
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the file ({exc.strerror or exc})") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a UTF-8 text file ({exc.reason} at byte "
                            f"{exc.start})") from exc
    try:
        return tomllib.loads(text)
    except (RecursionError, ValueError) as exc:  # tomllib.TOMLDecodeError is a ValueError
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc


def load_scenario(path: str | os.PathLike[str], *,
                  fmu_dirs: Sequence[str | os.PathLike[str]] | None = None) -> LoadedScenario:
    """Read, validate and resolve a scenario file, given as a path or a shipped name.

    Parameters
    ----------
    path : str or path-like
        The TOML scenario file, or the name of a shipped scenario (``"paper-table1"``;
        :func:`cosim_formation.resources.resolve_scenario`, as every command does).
    fmu_dirs : sequence of path-like, optional
        Folders searched for plant FMUs after the scenario's own folder;
        :func:`~cosim_formation.resources.default_fmu_dirs` when omitted.

    Returns
    -------
    LoadedScenario

    Raises
    ------
    ScenarioError
        Listing every problem, each with the file, the key and what is allowed; a
        campaign file is refused with the command that flies it.

    """
    given = os.fspath(path)
    path = resolve_scenario(path)
    data = read_toml(path)
    if file_kind(data) == CAMPAIGN:
        raise ScenarioError(f"{path}: this is a campaign (it has 'base' and parameters), not "
                            f"a scenario: use 'cosim-formation sweep {given}'")
    return scenario_from_data(data, path=path, source=str(path), fmu_dirs=fmu_dirs)


def scenario_from_data(data: Any, *, path: Path, source: str,
                       fmu_dirs: Sequence[str | os.PathLike[str]] | None = None
                       ) -> LoadedScenario:
    """Validate scenario data (a parsed TOML table) and find its plant FMUs.

    Parameters
    ----------
    data : Any
        The scenario as a dict, e.g. from :func:`read_toml`.
    path : Path
        The scenario file it stands for: plant FMUs are looked up beside it first.
    source : str
        What error messages call it (the file, or a campaign run).
    fmu_dirs : sequence of path-like, optional
        Further folders for plant FMUs, as for :func:`load_scenario`.

    Raises
    ------
    ScenarioError
        Listing every problem, each with the source, the key and what is allowed.

    """
    scenario = validate(data, source=source)
    plants, problems = {}, []
    for i, vehicle in enumerate(scenario.vehicles):
        found = find_fmu(vehicle.plant, folder=path.parent, fmu_dirs=fmu_dirs)
        if found is None:
            problems.append(missing_fmu(vehicle.plant, folder=path.parent, fmu_dirs=fmu_dirs,
                                        what=f"vehicles[{i}].plant"))
        else:
            plants[vehicle.name] = found
    if problems:
        raise problems_error(source, problems)
    return LoadedScenario(path=path, scenario=scenario, plants=plants)


def validate(data: Any, *, source: str) -> Scenario:
    """Validate parsed TOML against the schema.

    Raises
    ------
    ScenarioError
        Listing every problem found.

    """
    scenario = validate_table(Scenario, data, source=source)
    problems = record_problems(scenario)
    if problems:
        raise problems_error(source, problems)
    return scenario


def validate_table(model: type[TableT], data: Any, *, source: str,
                   at: tuple[str, ...] = ()) -> TableT:
    """Validate one table of a scenario file against its part of the schema.

    Parameters
    ----------
    model : type
        The schema class of the table (:class:`Scenario` for the whole file).
    data : Any
        The parsed table.
    source : str
        What error messages call the file.
    at : tuple of str
        The table's keys from the top of the file (``("design",)``); the messages name
        the keys from there, as for the whole file.

    Raises
    ------
    ScenarioError
        Listing every problem found.

    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise problems_error(source, _messages(exc, at=at)) from None


#: problems listed in full in one message; beyond, a count per kind of key
SHOWN_PROBLEMS = 10


def problems_error(source: str, problems: list[str], *, shown: int | None = SHOWN_PROBLEMS
                   ) -> ScenarioError:
    """One error listing ``problems`` of ``source``: the first ``shown`` (None: all) in full."""
    if len(problems) == 1:
        return ScenarioError(f"{source}: {problems[0]}")
    lines = [f"  {source}: {p}" for p in problems[:shown]]
    rest = problems[shown:] if shown is not None else []
    if rest:
        kinds = Counter(re.sub(r"\[\d+\]", "[*]", p.split(":", 1)[0]) for p in rest)
        lines.append(f"  ... and {len(rest)} more: " + ", ".join(
            f"{count} on {kind}" for kind, count in kinds.most_common()))
    return ScenarioError(f"{source}: {len(problems)} problems:\n" + "\n".join(lines))


# --- turning pydantic's errors into the file's keys -----------------------------------
def _clean(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """Drop union tags and cut at pydantic's union-member descriptors."""
    kept: list[Any] = []
    for part in loc:
        if isinstance(part, int):
            kept.append(part)
            continue
        part = str(part)
        if part in _TAGS and kept and isinstance(kept[-1], int):
            continue
        if not _KEY.match(part) or part in _TYPE_WORDS:
            break
        kept.append(part)
    return tuple(kept)


def key_name(loc: tuple[Any, ...]) -> str:
    """``("vehicles", 0, "mass")`` -> ``"vehicles[0].mass"``."""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def _messages(exc: ValidationError, *, at: tuple[str, ...] = ()) -> list[str]:
    merged: dict[tuple[Any, ...], list[str]] = {}
    for err in exc.errors(include_url=False):
        loc = at + _clean(tuple(err["loc"]))
        lines = merged.setdefault(loc, [])
        for line in _message(err, loc).split("\n"):
            if line not in lines:
                lines.append(line)
    problems = []
    for loc, texts in merged.items():
        if len(texts) > 1 and all(t.startswith("expected") for t in texts):
            problems.append(f"{key_name(loc)}: " + ", or ".join(texts))
            continue
        # the checks across tables (at the top level) name their keys themselves
        problems.extend(f"{key_name(loc)}: {t}" if loc else t for t in texts)
    return problems


def found_text(value: Any) -> str:
    """``repr(value)``, cut to 60 characters, for the messages' ``found ...``."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _message(err: Mapping[str, Any], loc: tuple[Any, ...]) -> str:
    kind = err["type"]
    if kind == "missing":
        return "required key is missing"
    if kind == "extra_forbidden":
        allowed = _allowed_keys(loc[:-1])
        where = f" (allowed: {', '.join(allowed)})" if allowed else ""
        return f"unknown key{suggest(str(loc[-1]), allowed) if loc else ''}{where}"
    if kind in EXPECTED:
        return f"{EXPECTED[kind]}, found {found_text(err.get('input'))}"
    if kind == "string_pattern_mismatch":
        return ("expected a name of letters and digits, starting with a letter (single '_' "
                f"between parts allowed), found {found_text(err.get('input'))}")
    message = str(err["msg"])
    if kind == "value_error":
        return message.removeprefix("Value error, ")
    if kind == "union_tag_invalid":
        ctx = err.get("ctx", {})
        return (f"kind = {ctx.get('tag')!r} is not allowed (allowed: "
                f"{ctx.get('expected_tags')})")
    message = message.replace("Input should be", "expected").replace(
        "List should have", "expected a list with").replace(
        "expected greater", "expected a value greater").replace(
        "expected less", "expected a value less")
    if "input" in err:
        found = found_text(err["input"])
        # a literal error lists the allowed values: 'a', 'b' or 'c'
        close = suggest(str(err["input"]), re.findall(r"'([^']*)'", message)) \
            if kind == "literal_error" else ""
        return f"{message}, found {found}{close}"
    return message


def _models_at(tp: Any, loc: tuple[Any, ...]) -> list[Any]:
    """The schema classes the annotation ``tp`` allows at ``loc`` below it.

    Annotated and unions are unwrapped; none where the keys cannot be followed.
    """
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is typing.Annotated:
        return _models_at(args[0], loc)
    if origin in (typing.Union, types.UnionType):
        return [model for arg in args for model in _models_at(arg, loc)]
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        if not loc:
            return [tp]
        info = tp.model_fields.get(loc[0]) if isinstance(loc[0], str) else None
        return [] if info is None else _models_at(info.annotation, loc[1:])
    if loc and origin is list and isinstance(loc[0], int):
        return _models_at(args[0], loc[1:])
    if loc and origin is dict and isinstance(loc[0], str):
        return _models_at(args[1], loc[1:])
    return []


def _allowed_keys(loc: tuple[Any, ...]) -> list[str]:
    """The keys allowed in the table at ``loc`` (empty when it cannot be told)."""
    return list(dict.fromkeys(k for model in _models_at(Scenario, loc)
                              for k in model.model_fields))
