"""The runs of a campaign: grid points times repetitions, random draws seeded per run.

Run ``i`` belongs to grid point ``i // runs`` (the grid parameters in file order, the
first varying slowest) and draws its random parameters, in file order, from
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(i, 0)))``; its scenario seed
(when ``reseed``) comes from ``SeedSequence(seed, spawn_key=(i, 1))``. So a run's values
depend only on the campaign and its index: the same on any worker, in any order, after
any interruption.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from cosim_formation.scenario import keypath
from cosim_formation.sweep.campaign import LoadedCampaign
from cosim_formation.sweep.schema import (
    Campaign,
    ChoiceParameter,
    GridParameter,
    NormalParameter,
    UniformParameter,
)


@dataclass(frozen=True)
class RunSpec:
    """One run: its index, parameter values and the scenario data to fly.

    Attributes
    ----------
    index : int
        Run number, 0 to ``total_runs - 1``.
    values : dict
        Parameter column -> value (plain Python values, as in the TOML).
    scenario_seed : int or None
        The run's ``simulation.seed`` (None: the base scenario's).
    scenario : dict
        Parsed-TOML data of the run's scenario (not validated yet).

    """

    index: int
    values: dict[str, Any]
    scenario_seed: int | None
    scenario: dict[str, Any]


def draw(campaign: Campaign, index: int) -> dict[str, Any]:
    """The parameter values of run ``index`` (column -> value)."""
    sizes = [len(p.values) for p in campaign.grid]
    point = index // campaign.runs
    grid_index = dict(zip([id(p) for p in campaign.grid],
                          np.unravel_index(point, sizes) if sizes else (), strict=True))
    rng = np.random.default_rng(np.random.SeedSequence(campaign.seed, spawn_key=(index, 0)))
    values: dict[str, Any] = {}
    for p in campaign.parameters:
        if isinstance(p, GridParameter):
            value = p.values[int(grid_index[id(p)])]
        elif isinstance(p, ChoiceParameter):
            weights = None if p.weights is None else np.asarray(p.weights) / sum(p.weights)
            value = p.values[int(rng.choice(len(p.values), p=weights))]
        elif isinstance(p, UniformParameter):
            value = float(rng.uniform(p.low, p.high))
        elif isinstance(p, NormalParameter):
            value = float(np.clip(rng.normal(p.mean, p.std),
                                  -np.inf if p.low is None else p.low,
                                  np.inf if p.high is None else p.high))
        else:  # pragma: no cover - the schema admits no other kind
            raise TypeError(type(p).__name__)
        # numpy scalars as Python numbers
        values[p.column] = value.item() if isinstance(value, np.generic) else value
    return values


def scenario_seed(campaign: Campaign, index: int) -> int | None:
    """The ``simulation.seed`` of run ``index`` (None when the campaign does not reseed)."""
    if not campaign.reseed:
        return None
    state = np.random.SeedSequence(campaign.seed, spawn_key=(index, 1)).generate_state(
        2, dtype=np.uint32)
    return (int(state[0]) << 31) ^ int(state[1])


def spec(loaded: LoadedCampaign, index: int) -> RunSpec:
    """The whole description of run ``index``."""
    campaign = loaded.campaign
    if not 0 <= index < campaign.total_runs:
        raise IndexError(f"run {index} (the campaign has {campaign.total_runs} runs)")
    values = draw(campaign, index)
    seed = scenario_seed(campaign, index)
    data = copy.deepcopy(loaded.base)
    if seed is not None:
        data.setdefault("simulation", {})["seed"] = seed
    for p in campaign.parameters:
        for key in p.keys:
            keypath.assign(data, key, values[p.column])
    return RunSpec(index=index, values=values, scenario_seed=seed, scenario=data)


#: up to this many grid points, the order spreads them by farthest-point selection
SPREAD_POINTS = 4096


def point_order(sizes: list[int]) -> list[int]:
    """The grid points in an order whose every beginning spreads over the grid.

    Each next point is the one farthest from those chosen (the grid's axes scaled to
    [0, 1]; ties to the lowest index), from the first point on; a grid of more than
    :data:`SPREAD_POINTS` points is taken in bit-reversed order instead. So the first few
    runs of a campaign, as ``--max-runs`` flies them, cover the grid's corners and middle
    rather than one cell.
    """
    total = int(np.prod(sizes)) if sizes else 1
    if total <= 1:
        return list(range(total))
    if total > SPREAD_POINTS:
        bits = (total - 1).bit_length()
        reversed_ = [int(f"{i:0{bits}b}"[::-1], 2) for i in range(1 << bits)]
        return [i for i in reversed_ if i < total]
    grid = np.stack(np.unravel_index(np.arange(total), sizes), axis=1).astype(float)
    grid /= np.maximum(np.array(sizes, dtype=float) - 1.0, 1.0)
    chosen = [0]
    nearest = np.linalg.norm(grid - grid[0], axis=1)
    nearest[0] = -1.0
    for _ in range(total - 1):
        k = int(np.argmax(nearest))
        chosen.append(k)
        nearest = np.minimum(nearest, np.linalg.norm(grid - grid[k], axis=1))
        nearest[chosen] = -1.0
    return chosen


def run_order(campaign: Campaign) -> list[int]:
    """Every run index, the order the runs are flown in: spread over the grid first.

    The first repetition of every grid point (in :func:`point_order`), then the second,
    and so on: ``--max-runs N`` flies N different grid points when the grid has N.
    """
    points = point_order([len(p.values) for p in campaign.grid])
    return [point * campaign.runs + rep for rep in range(campaign.runs) for point in points]


def specs(loaded: LoadedCampaign, indices: list[int] | None = None) -> Iterator[RunSpec]:
    """The runs (all, or the given indices), made one at a time."""
    for index in range(loaded.campaign.total_runs) if indices is None else indices:
        yield spec(loaded, index)
