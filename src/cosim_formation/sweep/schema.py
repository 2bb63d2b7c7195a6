"""The campaign schema: a base scenario, the parameters to vary, runs, seed (pydantic v2).

A campaign file (see ``scenarios/campaigns/*.toml``) has the keys

- ``title``, ``description`` (text);
- ``base``: the scenario file the runs start from (relative to the campaign file);
- ``runs``: runs per point of the grid (1 by default; the random parameters are drawn
  afresh for each run), so a campaign has ``runs`` x (product of the grid sizes) runs;
- ``seed``: the seed of every draw; run ``i`` draws from ``SeedSequence(seed,
  spawn_key=(i,))``, so its values do not depend on the other runs or on their order;
- ``reseed``: give each run its own ``simulation.seed`` (drawn the same way; true by
  default, so that link losses differ between runs);
- ``[set]``: key path -> value, applied to every run (e.g. a shorter ``simulation.stop_time``);
- ``[[parameters]]``: ``key`` (a key path, or a list of key paths that all take the same
  value; see :mod:`cosim_formation.scenario.keypath`), optional ``name`` (its column in the
  table; the first key path by default), optional ``unit`` (shown on the report's axes
  and tables; by default the unit of the key, :func:`cosim_formation.scenario.keypath.unit`:
  ``links[*].delay_states`` is in s) and ``kind``:

  - ``"grid"``: ``values`` (every run of the grid point takes one of them; the grid is the
    Cartesian product of all grid parameters, the first one varying slowest);
  - ``"choice"``: ``values`` and optional ``weights`` (drawn per run);
  - ``"uniform"``: ``low``, ``high`` (drawn per run);
  - ``"normal"``: ``mean``, ``std``, optional ``low`` / ``high`` (the draw is clipped to them);

- ``[report]``: ``metric`` (a column of the table; ``max_error`` by default: the largest
  formation error of any follower after the settle time, m), ``limit`` (the value the
  metric must stay below, in the metric's unit), ``x`` and ``y`` (the parameters the
  figures are drawn against; the first two by default).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from cosim_formation.limits import MAX_VALUE
from cosim_formation.scenario.schema import ordered

#: largest number of runs of a campaign
MAX_RUNS = 1_000_000
#: columns every run has besides its parameters
FIXED_COLUMNS = ("run", "status", "error", "scenario_seed")
#: metrics of every run (None when not known), in table order
METRICS = ("max_error", "rms_error", "final_error", "min_distance", "lost_fraction",
           "time_reached", "wall_time")
#: metrics of each follower, columns ``<follower>.<metric>``
FOLLOWER_METRICS = ("max_after_settle", "rms_after_settle", "final_error_norm",
                    "age_states_max", "age_outputs_max")

Text = Annotated[str, Field(min_length=1)]
#: a parameter bound or moment: finite, |x| <= MAX_VALUE (the scenario checks each value)
Finite = Annotated[float, Field(ge=-MAX_VALUE, le=MAX_VALUE)]


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


class _Parameter(_Table):
    key: Text | Annotated[list[Text], Field(min_length=1)]
    name: Text | None = None
    unit: Text | None = None

    @property
    def keys(self) -> list[str]:
        """The key paths this parameter sets."""
        return [self.key] if isinstance(self.key, str) else list(self.key)

    @property
    def column(self) -> str:
        """Its column in the table."""
        return self.name or self.keys[0]

    @property
    def axis_unit(self) -> str:
        """Its unit: ``unit``, else the one its first key path names, else ``"-"``."""
        from cosim_formation.scenario.keypath import unit

        if self.unit is not None:
            return self.unit
        try:
            return unit(self.keys[0]) or "-"
        except ValueError:  # not a key path: the campaign loader says so
            return "-"


class GridParameter(_Parameter):
    """Every value in turn (one axis of the grid)."""

    kind: Literal["grid"]
    values: Annotated[list[Any], Field(min_length=1)]


class ChoiceParameter(_Parameter):
    """One of ``values`` per run, with probabilities proportional to ``weights``."""

    kind: Literal["choice"]
    values: Annotated[list[Any], Field(min_length=1)]
    weights: list[Annotated[float, Field(ge=0.0, le=MAX_VALUE)]] | None = None

    @model_validator(mode="after")
    def _weights(self) -> ChoiceParameter:
        if self.weights is not None:
            if len(self.weights) != len(self.values):
                raise ValueError(f"weights ({len(self.weights)}) and values "
                                 f"({len(self.values)}) must have the same length")
            if not sum(self.weights) > 0:
                raise ValueError("weights must not all be zero")
        return self


class UniformParameter(_Parameter):
    """Uniform on [low, high)."""

    kind: Literal["uniform"]
    low: Finite
    high: Finite

    _ordered = ordered("high", "low", word="greater than")


class NormalParameter(_Parameter):
    """Normal with ``mean`` and ``std``, clipped to [low, high] when given."""

    kind: Literal["normal"]
    mean: Finite
    std: Annotated[float, Field(gt=0.0, le=MAX_VALUE)]
    low: Finite | None = None
    high: Finite | None = None

    _ordered = ordered("high", "low", word="greater than")


Parameter = Annotated[GridParameter | ChoiceParameter | UniformParameter | NormalParameter,
                      Field(discriminator="kind")]


class CampaignReport(_Table):
    """What the report measures and draws."""

    metric: Text = "max_error"
    limit: Annotated[float, Field(gt=0.0, le=MAX_VALUE)] | None = None
    x: Text | None = None
    y: Text | None = None


class Campaign(_Table):
    """A whole Monte-Carlo campaign."""

    title: str = ""
    description: str = ""
    base: Text
    runs: Annotated[int, Field(ge=1, le=MAX_RUNS)] = 1
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    reseed: bool = True
    set: dict[str, Any] = Field(default_factory=dict)
    parameters: list[Parameter] = Field(default_factory=list)
    report: CampaignReport = Field(default_factory=CampaignReport)

    @property
    def grid(self) -> list[GridParameter]:
        """The grid parameters, in file order."""
        return [p for p in self.parameters if isinstance(p, GridParameter)]

    @property
    def total_runs(self) -> int:
        """Number of runs: ``runs`` x the product of the grid sizes."""
        return self.runs * math.prod(len(p.values) for p in self.grid)

    @property
    def columns(self) -> list[str]:
        """The parameter columns, in file order."""
        return [p.column for p in self.parameters]

    @property
    def units(self) -> dict[str, str]:
        """Parameter column -> its unit (``"-"``: none), in file order."""
        return {p.column: p.axis_unit for p in self.parameters}

    @model_validator(mode="after")
    def _consistent(self) -> Campaign:
        problems = []
        columns = self.columns
        for i, column in enumerate(columns):
            if columns.index(column) != i:
                problems.append(f"parameters[{i}].name: {column!r} is used twice (give each "
                                "parameter its own name)")
            if column in FIXED_COLUMNS:
                problems.append(f"parameters[{i}].name: {column!r} is a fixed column (not "
                                f"allowed: {', '.join(FIXED_COLUMNS)})")
        for axis in ("x", "y"):
            chosen = getattr(self.report, axis)
            if chosen is not None and chosen not in columns:
                problems.append(f"report.{axis}: {chosen!r} is not a parameter (allowed: "
                                f"{columns})")
        if self.total_runs > MAX_RUNS:
            problems.append(f"runs: {self.total_runs} runs in all; at most {MAX_RUNS}")
        if problems:
            raise ValueError("\n".join(problems))
        return self
