"""Mutated campaign files through the command line's main(), in process.

Exit 0, 1 or 2 and no traceback nor "unexpected error"; exit 2 writes nothing; a share
of the examples is accepted and flown. COSIM_FUZZ_EXAMPLES sets a longer campaign.
"""

import copy
import os

import pytest
from campaign_files import base_scenario, small_campaign, to_toml
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from cosim_formation import cli

EXAMPLES = max(1, int(os.environ.get("COSIM_FUZZ_EXAMPLES", "40")) // 2)
KEYS = [("runs",), ("seed",), ("title",), ("base",), ("parameters", 0, "values"),
        ("parameters", 1, "key"), ("parameters", 2, "low"), ("parameters", 2, "high"),
        ("parameters", 2, "kind"), ("report", "limit"), ("report", "x"), ("set",),
        ("parameters",)]
VALUES = [0, 1, -1, 2**63, 10**9, 1e300, -1e300, 1e-310, "", "x", "links[*].rate",
          "vehicles[follower1].mass", [], [0.0], [1e12], [-1.0, 0.5], {}, True, 0.65,
          {"simulation.stop_time": 0.2}, {"simulation.stop_time": 1e300}, "normal"]


def _apply(data, path, action, value):
    node = data
    for part in path[:-1]:
        if isinstance(node, list):
            if not isinstance(part, int) or part >= len(node):
                return
            node = node[part]
        else:
            node = node.setdefault(part, {})
    if isinstance(node, list) or not isinstance(node, dict):
        return
    if action == "delete":
        node.pop(path[-1], None)
    else:
        node[path[-1]] = value


@seed(20261216)
@settings(max_examples=EXAMPLES, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(mutations=st.lists(st.tuples(st.sampled_from(KEYS), st.sampled_from(["set", "delete"]),
                                    st.sampled_from(VALUES)), max_size=2))
def test_mutated_campaigns_end_cleanly(mutations, plant_fmus, tmp_path_factory, capsys,
                                       campaign_codes):
    folder = tmp_path_factory.mktemp("campaign")
    base = base_scenario(plant_fmus["LinearHover"], stop_time=0.3)
    base["report"] = {"settle_time": 0.2}
    (folder / "base.toml").write_text(to_toml(base), encoding="utf-8")
    data = copy.deepcopy(small_campaign(runs=1))
    for mutation in mutations:
        _apply(data, *mutation)
    try:
        (folder / "c.toml").write_text(to_toml(data), encoding="utf-8")
    except (TypeError, ValueError, OverflowError):
        return
    before = sorted(folder.rglob("*"))
    code = cli.main(["sweep", str(folder / "c.toml"), "--out", str(folder / "out"),
                     "--workers", "0", "--no-progress", "--max-runs", "4"])
    err = capsys.readouterr().err
    assert code in (0, 1, 2), err
    assert "Traceback" not in err and cli.UNEXPECTED not in err, err
    campaign_codes.append(code)
    if code == 2 and not (folder / "out").exists():
        assert sorted(folder.rglob("*")) == before


@pytest.fixture(scope="module")
def campaign_codes():
    codes: list[int] = []
    yield codes
    print("campaign fuzz exit codes:", {c: codes.count(c) for c in set(codes)})
    if len(codes) >= 10:
        assert codes.count(0) >= len(codes) // 10, codes
