"""Load a campaign file: read the TOML, validate it whole, check its base and key paths.

Every problem is reported at once, one per line, each naming the campaign file and the
key (``parameters[1].low``), like the scenario loader does. The base scenario is loaded
with :func:`~cosim_formation.scenario.load_scenario` (its errors name the base file),
then the ``[set]`` values are applied and the result validated; each key path of
``[set]`` and of the parameters must exist in the base scenario (only its last key may
be new, and then it must be a key the scenario schema allows).
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from cosim_formation.errors import ScenarioError
from cosim_formation.resources import SCENARIO, file_kind, resolve_scenario, suggest
from cosim_formation.scenario import keypath, loader
from cosim_formation.scenario import schema as scenario_schema
from cosim_formation.scenario.loader import EXPECTED, key_name, load_scenario, read_toml, validate
from cosim_formation.sweep.schema import (
    FOLLOWER_METRICS,
    METRICS,
    Campaign,
    CampaignReport,
    ChoiceParameter,
    GridParameter,
    NormalParameter,
    UniformParameter,
)

_EXPECTED = {**EXPECTED, "union_tag_not_found": "expected a table with kind = 'grid', "
             "'choice', 'uniform' or 'normal'"}
#: each kind of parameter's table
_KINDS: dict[str, type[BaseModel]] = {"grid": GridParameter, "choice": ChoiceParameter,
                                      "uniform": UniformParameter, "normal": NormalParameter}


@dataclass(frozen=True)
class LoadedCampaign:
    """A validated campaign and its base scenario.

    Attributes
    ----------
    path : Path
        The campaign file.
    campaign : Campaign
        Its validated content.
    base_path : Path
        The base scenario file.
    base : dict
        The base scenario's parsed TOML with ``[set]`` applied (every run starts from it).
    fmu_dirs : list of Path or None
        Folders searched for plant FMUs (None: the scenario loader's defaults).
    fingerprint : str
        SHA-256 of the campaign and of ``base``: runs of one campaign share it.

    """

    path: Path
    campaign: Campaign
    base_path: Path
    base: dict[str, Any]
    fmu_dirs: list[Path] | None
    fingerprint: str


def load_campaign(path: str | os.PathLike[str], *,
                  fmu_dirs: Sequence[str | os.PathLike[str]] | None = None) -> LoadedCampaign:
    """Read and check a campaign file.

    Parameters
    ----------
    path : str or path-like
        The campaign TOML file, or the name of a shipped one
        (``"campaigns/delay-loss-limit"``).
    fmu_dirs : sequence of path-like, optional
        Folders searched for plant FMUs after the base scenario's folder.

    Returns
    -------
    LoadedCampaign

    Raises
    ------
    ScenarioError
        Listing every problem, each with the file and the key.

    """
    given = os.fspath(path)
    path = resolve_scenario(path)
    data = read_toml(path)
    if file_kind(data) == SCENARIO:
        raise ScenarioError(f"{path}: this is a scenario (it has [[vehicles]]), not a "
                            f"campaign: use 'cosim-formation run {given}'")
    try:
        campaign = Campaign.model_validate(data)
    except ValidationError as exc:
        raise loader.problems_error(str(path), _messages(exc), shown=None) from None
    base_path = (path.parent / campaign.base).resolve()
    if not base_path.is_file():
        raise ScenarioError(f"{path}: base: no scenario file {campaign.base!r} (looked for "
                            f"{base_path})")
    dirs = None if fmu_dirs is None else [Path(d) for d in fmu_dirs]
    load_scenario(base_path, fmu_dirs=dirs)
    base = read_toml(base_path)
    problems = []
    for key, value in campaign.set.items():
        try:
            keypath.assign(base, key, value)
        except ScenarioError as exc:
            problems.append(f"set.{json.dumps(key)}: {exc}")
    if problems:
        raise loader.problems_error(str(path), problems, shown=None)
    validate(base, source=f"{path} (base {campaign.base} with [set] applied)")
    problems = _key_problems(base, campaign) + _metric_problems(base, campaign)
    if problems:
        raise loader.problems_error(str(path), problems, shown=None)
    text = json.dumps({"campaign": campaign.model_dump(mode="json"), "base": base},
                      sort_keys=True)
    fingerprint = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return LoadedCampaign(path=path, campaign=campaign, base_path=base_path, base=base,
                          fmu_dirs=dirs, fingerprint=fingerprint)


def _first_value(parameter: Any) -> Any:
    if isinstance(parameter, GridParameter | ChoiceParameter):
        return parameter.values[0]
    if isinstance(parameter, NormalParameter):
        return parameter.mean
    return parameter.low


def _key_problems(base: dict[str, Any], campaign: Campaign) -> list[str]:
    """Key paths that name nothing, or add a key the scenario schema does not allow."""
    problems = []
    trial = copy.deepcopy(base)
    owners: dict[tuple[Any, ...], str] = {}
    for i, parameter in enumerate(campaign.parameters):
        for j, key in enumerate(parameter.keys):
            where = f"parameters[{i}].key" + (f"[{j}]" if not isinstance(parameter.key, str)
                                              else "")
            try:
                places = keypath.locate(copy.deepcopy(trial), key, create=True)
                keypath.assign(trial, key, _first_value(parameter))
            except ScenarioError as exc:
                problems.append(f"{where}: {exc}")
                continue
            owners.update({new: f"{where} ({key!r})" for _, _, new in places if new})
    if not owners:
        return problems
    try:  # the added keys (owners: location -> who added it) the scenario refuses
        scenario_schema.Scenario.model_validate(trial)
    except ValidationError as exc:
        problems += [f"{owners[tuple(err['loc'])]}: the scenario has no key "
                     f"{key_name(tuple(err['loc']))!r}"
                     for err in exc.errors(include_url=False)
                     if err["type"] == "extra_forbidden" and tuple(err["loc"]) in owners]
    return problems


def _metric_problems(base: dict[str, Any], campaign: Campaign) -> list[str]:
    followers = [v.get("name") for v in base.get("vehicles", []) if v.get("role") == "follower"]
    allowed = [*METRICS, *(f"{f}.{m}" for f in followers for m in FOLLOWER_METRICS)]
    if campaign.report.metric in allowed:
        return []
    return [f"report.metric: unknown metric {campaign.report.metric!r} (allowed: "
            f"{', '.join(allowed)})"]


def _messages(exc: ValidationError) -> list[str]:
    problems = []
    for err in exc.errors(include_url=False):
        loc = tuple(p for p in err["loc"] if p not in _KINDS)
        cut = next((n for n, p in enumerate(loc) if isinstance(p, str) and
                    not p.replace("_", "a").isalnum()), len(loc))
        loc = loc[:cut]
        text = _message(err)
        if err["type"] == "extra_forbidden":
            allowed = _allowed(tuple(err["loc"]))
            text += f"{suggest(str(err['loc'][-1]), allowed)} (allowed: {', '.join(allowed)})"
        line = f"{key_name(loc)}: {text}" if loc else text
        for part in line.split("\n"):
            if part not in problems:
                problems.append(part)
    return problems


def _allowed(raw: tuple[Any, ...]) -> list[str]:
    """The keys allowed in the table that holds the unknown key at ``raw``."""
    if raw[0] == "report" and len(raw) == 2:
        return list(CampaignReport.model_fields)
    if raw[0] == "parameters" and len(raw) == 4 and raw[2] in _KINDS:
        return list(_KINDS[raw[2]].model_fields)
    return list(Campaign.model_fields)


def _message(err: Mapping[str, Any]) -> str:
    kind = err["type"]
    found = loader.found_text(err.get("input"))
    if kind == "missing":
        return "required key is missing"
    if kind == "extra_forbidden":
        return "unknown key"
    if kind in _EXPECTED:
        return f"{_EXPECTED[kind]}, found {found}"
    if kind == "value_error":
        return str(err["msg"]).removeprefix("Value error, ")
    if kind == "union_tag_invalid":
        ctx = err.get("ctx", {})
        return f"kind = {ctx.get('tag')!r} is not allowed (allowed: {ctx.get('expected_tags')})"
    message = str(err["msg"]).replace("Input should be", "expected")
    if kind == "literal_error":
        return f"{message}, found {found}" + suggest(str(err.get("input")),
                                                      re.findall(r"'([^']*)'", message))
    return f"{message}, found {found}"
