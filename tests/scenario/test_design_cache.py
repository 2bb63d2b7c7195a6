"""The on-disk design cache gives back exactly the computed designs, keyed by their inputs."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation import cachedir
from cosim_formation.scenario import design_cache
from cosim_formation.scenario.builder import _compute_design, design
from cosim_formation.scenario.loader import load_scenario


def _assert_same(a, b, where="") -> None:
    """Field by field: arrays equal bit for bit with the same dtype and shape."""
    assert type(a) is type(b), where
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(x):
            _assert_same(x, y, f"{where}.{f.name}")
        elif isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, f"{where}.{f.name}"
            assert np.array_equal(x, y, equal_nan=True), f"{where}.{f.name}"
            assert x.tobytes() == y.tobytes(), f"{where}.{f.name}"
        else:
            assert x == y, f"{where}.{f.name}"


@pytest.fixture()
def cache(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv(cachedir.ENV, str(folder))
    return folder


def test_tests_do_not_use_the_users_cache() -> None:
    chosen = cachedir.cache_dir()
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    assert chosen is not None and user not in chosen.parents and chosen != user


def test_a_stored_design_is_the_computed_one(write, linear_fmu, cache) -> None:
    data = base_scenario(linear_fmu)
    data["vehicles"][2]["mass"] = 0.7  # two distinct follower designs
    loaded = load_scenario(write(data))
    fresh = _compute_design(loaded)
    first = design(loaded)  # computes and stores
    assert len(list((cache / "designs").glob("*.npz"))) == 1
    second = design(loaded)  # read back
    for got in (first, second):
        _assert_same(fresh[0], got[0], "leader")
        assert list(got[1]) == list(fresh[1])
        for name in fresh[1]:
            _assert_same(fresh[1][name], got[1][name], name)
    assert second[1]["follower1"] is not second[1]["follower2"]


def test_equal_followers_share_one_design(write, linear_fmu, cache) -> None:
    loaded = load_scenario(write(base_scenario(linear_fmu)))
    design(loaded)
    _, followers = design(loaded)
    assert followers["follower1"] is followers["follower2"]


@pytest.mark.parametrize("change", [
    lambda d: d.setdefault("design", {}).update(Q=[2.0] * 30),
    lambda d: d.setdefault("design", {}).update(g=9.8),
    lambda d: d["vehicles"][1].update(mass=0.65),
    lambda d: d["vehicles"][0].update(mass=2.1),
])
def test_the_key_follows_every_input(write, linear_fmu, change) -> None:
    data = base_scenario(linear_fmu)
    before = design_cache.design_key(load_scenario(write(data)))
    change(data)
    assert design_cache.design_key(load_scenario(write(data))) != before


def test_a_mass_the_design_does_not_use_leaves_the_key(write, linear_fmu) -> None:
    data = base_scenario(linear_fmu)
    data["design"] = {"follower_mass": 0.64}
    before = design_cache.design_key(load_scenario(write(data)))
    data["vehicles"][1]["mass"] = 0.7
    assert design_cache.design_key(load_scenario(write(data))) == before


def test_an_unreadable_entry_is_computed_again(write, linear_fmu, cache) -> None:
    loaded = load_scenario(write(base_scenario(linear_fmu)))
    design(loaded)
    (entry,) = (cache / "designs").glob("*.npz")
    entry.write_bytes(b"not an npz file")
    leader, _ = design(loaded)
    _assert_same(_compute_design(loaded)[0], leader, "leader")
    assert entry.read_bytes()[:2] == b"PK"  # replaced by a good entry


def test_off_computes_every_time(write, linear_fmu, monkeypatch, tmp_path) -> None:
    monkeypatch.setenv(cachedir.ENV, "off")
    assert cachedir.cache_dir() is None
    loaded = load_scenario(write(base_scenario(linear_fmu)))
    first, second = design(loaded), design(loaded)
    assert first[0] is not second[0]
    _assert_same(first[0], second[0], "leader")


def test_every_field_of_the_designs_is_stored(write, linear_fmu, cache) -> None:
    """A field the cache cannot store would leave every design uncached: none may be."""
    loaded = load_scenario(write(base_scenario(linear_fmu)))
    arrays: dict = {}
    leader, followers = _compute_design(loaded)
    design_cache._flatten(leader, "L.", arrays)
    design_cache._flatten(followers["follower1"], "F.", arrays)
    design(loaded)
    assert len(list((cache / "designs").glob("*.npz"))) == 1


def test_the_key_has_the_versions_importlib_metadata_gives(monkeypatch, tmp_path) -> None:
    """The versions in the key are importlib.metadata's, installed or absent, by any name."""
    from importlib import metadata

    for name in (*design_cache._LIBRARIES, "fmpy", "PyYAML", "typing-extensions"):
        assert design_cache._version(name) == metadata.version(name), name
    assert design_cache._version("no-such-distribution-here") == "absent"
    (tmp_path / "Made_Up-2.5.dist-info").mkdir()
    (tmp_path / "Made_Up-2.5.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: made-up\nVersion: 2.5\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert design_cache._version("made.up") == metadata.version("made.up") == "2.5"
