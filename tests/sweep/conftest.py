"""Fixtures of the sweep tests: small campaigns written to files, a Dask cluster of 2."""

from __future__ import annotations

from pathlib import Path

import pytest
from campaign_files import base_scenario, child_processes, to_toml


@pytest.fixture()
def write_campaign(tmp_path, plant_fmus):
    """Write a base scenario and a campaign (dicts or text) side by side; the campaign path."""

    def _write(campaign, *, base=None, name="campaign.toml") -> Path:
        scenario = base_scenario(plant_fmus["LinearHover"]) if base is None else base
        (tmp_path / "base.toml").write_text(to_toml(scenario), encoding="utf-8")
        path = tmp_path / name
        path.write_text(campaign if isinstance(campaign, str) else to_toml(campaign),
                        encoding="utf-8")
        return path

    return _write


@pytest.fixture(scope="module")
def dask_client():
    """A local Dask cluster of 2 worker processes, 1 thread each, closed after the module."""
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"})
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()
    assert child_processes() == [], "cluster processes left running"
