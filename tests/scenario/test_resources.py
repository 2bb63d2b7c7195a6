"""Resource estimates before a run: refused with the record_every that would fit."""

import re

import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.resources import (
    MEMORY_SHARE,
    check_resources,
    estimate,
)
from role_signals import FOLLOWER_SIGNALS, LEADER_SIGNALS


def test_the_estimate_counts_rows_and_columns(linear_fmu, write):
    data = base_scenario(linear_fmu, stop_time=10.0)
    data["simulation"]["record_every"] = 7
    need = estimate(load_scenario(write(data)))
    assert need.rows == 1000 // 7 + 1
    columns = len(LEADER_SIGNALS) + 2 * len(FOLLOWER_SIGNALS)
    assert need.memory_columns == columns and need.memory_bytes == 8 * need.rows * columns


@pytest.mark.parametrize("kind", ["memory", "disk"])
def test_a_run_that_would_not_fit_is_refused_with_what_fits(kind, linear_fmu, write,
                                                            tmp_path):
    data = base_scenario(linear_fmu, stop_time=100.0)
    loaded = load_scenario(write(data))
    need = estimate(loaded)
    budget = need.memory_bytes // 10 if kind == "memory" else need.disk_bytes // 10
    options = {"memory": int(budget / MEMORY_SHARE), "disk": 10**15} if kind == "memory" \
        else {"memory": 10**15, "disk": budget}
    with pytest.raises(ScenarioError, match=r"record_every >= (\d+)") as info:
        check_resources(loaded, tmp_path / "out", **options)
    every = int(re.search(r"record_every >= (\d+)", str(info.value)).group(1))
    data["simulation"]["record_every"] = every
    check_resources(load_scenario(write(data)), tmp_path / "out", **options)  # fits
    data["simulation"]["record_every"] = max(1, every // 2)
    with pytest.raises(ScenarioError):
        check_resources(load_scenario(write(data)), tmp_path / "out", **options)


def test_the_command_refuses_before_flying(linear_fmu, write, tmp_path, capsys,
                                           monkeypatch):
    monkeypatch.setattr("cosim_formation.scenario.resources.available_memory",
                        lambda: 1000)
    out = tmp_path / "out"
    code = cli.main(["run", str(write(base_scenario(linear_fmu))), "--out", str(out),
                     "--no-progress"])
    assert code == 2 and "of memory it may use" in capsys.readouterr().err
    assert not out.exists()
