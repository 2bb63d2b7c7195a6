import itertools

import numpy as np
import pytest
from scipy import stats

from cosim_formation.sweep.sampling import draw, scenario_seed, spec
from cosim_formation.sweep.schema import Campaign


def campaign(parameters, **extra):
    return Campaign.model_validate({"base": "b.toml", "parameters": parameters, **extra})


GRID = [{"name": "a", "key": "x.a", "kind": "grid", "values": [1, 2, 3]},
        {"name": "b", "key": "x.b", "kind": "grid", "values": ["p", "q"]}]


def test_grid_is_the_cartesian_product_first_parameter_slowest():
    c = campaign(GRID, runs=2)
    assert c.total_runs == 12
    seen = [(draw(c, i)["a"], draw(c, i)["b"]) for i in range(c.total_runs)]
    expected = [pair for pair in itertools.product([1, 2, 3], ["p", "q"]) for _ in range(2)]
    assert seen == expected


def test_draws_depend_only_on_seed_and_run_index():
    params = [*GRID, {"name": "u", "key": "x.u", "kind": "uniform", "low": 0.0, "high": 1.0}]
    c = campaign(params, runs=3, seed=7)
    forward = [draw(c, i) for i in range(c.total_runs)]
    backward = [draw(c, i) for i in reversed(range(c.total_runs))][::-1]
    assert forward == backward
    # more runs per grid point or another seed: other values
    assert draw(campaign(params, runs=3, seed=8), 0)["u"] != forward[0]["u"]
    assert len({d["u"] for d in forward}) == c.total_runs
    seeds = [scenario_seed(c, i) for i in range(c.total_runs)]
    assert len(set(seeds)) == len(seeds)
    assert all(0 <= s < 2**63 for s in seeds)
    assert scenario_seed(campaign(params, reseed=False), 0) is None


def test_uniform_and_normal_follow_their_distributions():
    c = campaign([{"name": "u", "key": "x.u", "kind": "uniform", "low": -2.0, "high": 3.0},
                  {"name": "n", "key": "x.n", "kind": "normal", "mean": 1.0, "std": 0.5}],
                 runs=2000, seed=1)
    values = [draw(c, i) for i in range(c.total_runs)]
    u = np.array([v["u"] for v in values])
    n = np.array([v["n"] for v in values])
    assert stats.kstest(u, stats.uniform(loc=-2.0, scale=5.0).cdf).pvalue > 1e-3
    assert stats.kstest(n, stats.norm(loc=1.0, scale=0.5).cdf).pvalue > 1e-3
    assert abs(stats.pearsonr(u, n).statistic) < 0.1


def test_normal_is_clipped_and_choice_follows_its_weights():
    c = campaign([{"name": "n", "key": "x.n", "kind": "normal", "mean": 0.0, "std": 1.0,
                   "low": -0.5, "high": 0.5},
                  {"name": "c", "key": "x.c", "kind": "choice", "values": ["a", "b", "c"],
                   "weights": [1.0, 2.0, 7.0]}], runs=3000, seed=4)
    values = [draw(c, i) for i in range(c.total_runs)]
    n = np.array([v["n"] for v in values])
    assert n.min() == -0.5 and n.max() == 0.5
    inside = n[(n > -0.5) & (n < 0.5)]
    assert len(inside) / len(n) == pytest.approx(stats.norm.cdf(0.5) - stats.norm.cdf(-0.5),
                                                 abs=0.03)
    counts = [sum(v["c"] == k for v in values) for k in "abc"]
    assert stats.chisquare(counts, np.array([0.1, 0.2, 0.7]) * len(values)).pvalue > 1e-3


def test_spec_sets_every_key_and_the_seed(tmp_path):
    from cosim_formation.sweep.campaign import LoadedCampaign

    c = campaign([{"name": "d", "key": ["links[*].delay_states", "links[0].rate"],
                   "kind": "grid", "values": [0.5, 1.0]}], runs=1, seed=3)
    base = {"links": [{"sender": "a", "receiver": "b"}, {"sender": "b", "receiver": "a"}],
            "simulation": {"seed": 1}}
    loaded = LoadedCampaign(path=tmp_path / "c.toml", campaign=c, base_path=tmp_path / "b",
                            base=base, fmu_dirs=None, fingerprint="f")
    run = spec(loaded, 1)
    assert run.values == {"d": 1.0}
    assert [k["delay_states"] for k in run.scenario["links"]] == [1.0, 1.0]
    assert run.scenario["links"][0]["rate"] == 1.0
    assert run.scenario["simulation"]["seed"] == run.scenario_seed == scenario_seed(c, 1)
    assert base["links"][0] == {"sender": "a", "receiver": "b"}  # the base is untouched
    with pytest.raises(IndexError):
        spec(loaded, 2)
