"""The flight metrics: the C core is the Python reference bit for bit, and both are the
formulas over the whole run (numpy and scipy on every step, within 1e-12)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from cosim_formation.loop import library
from cosim_formation.loop.cores import CoreInstance
from cosim_formation.metrics import FlightMetrics, Window

H = 0.01


def _setup(n_followers: int, windows: list[Window], settle: float):
    """A FlightMetrics on a buffer of its own signals (one slot per signal)."""
    leader, followers = "L", [f"F{i}" for i in range(n_followers)]
    vehicles = [followers[-1], leader, *followers[:-1]] if followers else [leader]
    names = [f"{v}.{s}" for v in vehicles for s in ("x", "y", "z", "plant_x", "plant_y",
                                                       "plant_z")]
    names += [f"{f}.{s}" for f in followers for s in ("d_x", "d_y", "d_z", "age_states",
                                                        "age_outputs")]
    slots = {f"b.{n}": (i, 1) for i, n in enumerate(names)}
    master = SimpleNamespace(buffer=np.zeros(len(names)), slots=slots)
    ports = {n: (f"b.{n}", None) for n in names}

    def metrics() -> FlightMetrics:
        return FlightMetrics(leader=leader, followers=followers, vehicles=vehicles,
                             ports=ports, settle_time=settle, step=H, windows=windows)

    return master, names, metrics


def _fly(master, names, observer: FlightMetrics, rows: np.ndarray, *, in_c: bool) -> None:
    observer.start(master, 0.0, len(rows) - 1)
    if not in_c:
        for k, row in enumerate(rows):
            master.buffer[:] = row
            observer.step(k, k * H)
        return
    kernel = observer.kernel(master)
    lib, prefixes = library.build([kernel.spec])
    core = CoreInstance(lib, prefixes[0], kernel.spec, "metrics")
    try:
        core.set(kernel.parameters)
        core.start(0.0)
        for k, row in enumerate(rows):
            master.buffer[:] = row
            core.reals[kernel.in_vr] = master.buffer[kernel.in_buf]
            core.advance(k * H, H)
        kernel.finish(core)
    finally:
        core.free()


def _signals(rng, names: list[str], n: int, *, grid: bool) -> np.ndarray:
    """Random walks; on a grid of 1/8 m (exact distances, so that pairs tie)."""
    rows = np.cumsum(rng.normal(0.0, 0.05, (n, len(names))), axis=0)
    rows += rng.normal(0.0, 2.0, len(names))
    if grid:
        rows = np.round(rows * 8) / 8
    for j, name in enumerate(names):
        if name.endswith("age_outputs") or name.endswith("age_states"):  # ages: grow, reset
            age = np.zeros(n)
            for k in range(1, n):
                age[k] = 0.0 if rng.random() < 0.1 else age[k - 1] + H
            rows[:, j] = age
    return rows


CASES = [(0, False, 1), (1, False, 2), (2, True, 3), (5, True, 4), (36, False, 5),
         (36, True, 6)]


@pytest.mark.parametrize(("n_followers", "grid", "seed"), CASES)
def test_the_core_is_the_reference_bit_for_bit(n_followers, grid, seed):
    rng = np.random.default_rng(seed)
    windows = [Window(f"F{int(rng.integers(n_followers))}", float(a), float(a + b))
               for a, b in rng.uniform(0.0, 1.5, (3, 2))] if n_followers else []
    master, names, metrics = _setup(n_followers, windows, settle=0.7)
    rows = _signals(rng, names, 300, grid=grid)
    plain, native = metrics(), metrics()
    _fly(master, names, plain, rows, in_c=False)
    _fly(master, names, native, rows, in_c=True)
    np.testing.assert_array_equal(native.accumulators, plain.accumulators)
    assert native.result() == plain.result()


def test_the_numbers_are_the_formulas_over_every_step():
    rng = np.random.default_rng(11)
    windows = [Window("F1", 0.5, 2.0)]
    master, names, metrics = _setup(3, windows, settle=1.0)
    rows = _signals(rng, names, 250, grid=False)
    observer = metrics()
    _fly(master, names, observer, rows, in_c=True)
    got = observer.result()
    col = {n: rows[:, i] for i, n in enumerate(names)}
    t = np.arange(len(rows)) * H
    late = t >= 1.0 - 1e-9
    for f in observer.followers:
        e = np.column_stack([col[f"{f}.{a}"] - col[f"L.{a}"] - col[f"{f}.d_{a}"]
                             for a in "xyz"])
        norm = np.linalg.norm(e, axis=1)
        m = got["followers"][f]
        assert m["rms_after_settle"] == pytest.approx(np.sqrt(np.mean(norm[late] ** 2)),
                                                      rel=1e-9)
        assert m["max_after_settle"] == pytest.approx(norm[late].max(), rel=1e-9)
        assert m["final_error"] == pytest.approx(e[-1], rel=1e-9, abs=1e-12)
        assert m["age_outputs"]["mean"] == pytest.approx(col[f"{f}.age_outputs"].mean(),
                                                         rel=1e-9, abs=1e-12)
        assert m["age_states"]["max"] == pytest.approx(col[f"{f}.age_states"].max())
    true = np.stack([np.column_stack([col[f"{v}.plant_{a}"] for a in "xyz"])
                     for v in observer.vehicles], axis=1)
    distances = np.array([pdist(p) for p in true])  # (steps, pairs), scipy's pair order
    k, pair = np.unravel_index(np.argmin(distances), distances.shape)
    pairs = [(a, b) for a in range(4) for b in range(a + 1, 4)]
    assert got["min_distance"]["distance"] == pytest.approx(distances[k, pair], rel=1e-9)
    assert got["min_distance"]["time"] == pytest.approx(t[k])
    assert got["min_distance"]["pair"] == [observer.vehicles[i] for i in pairs[pair]]
    age = col["F1.age_outputs"]
    fresher = [t[j] for j in range(1, len(t)) if 0.5 + 1e-9 < t[j] < 2.0 - 1e-9
               and age[j] < age[j - 1] + H - 1e-9]
    assert got["relay"] == [{"follower": "F1", "down": [0.5, 2.0],
                             "time": pytest.approx(fresher[0])}]
    assert got["time_reached"] == pytest.approx(t[-1])


@pytest.mark.parametrize("in_c", [False, True])
def test_ties_go_to_the_earliest_step_then_the_first_pair(in_c):
    master, names, metrics = _setup(3, [], settle=0.0)
    col = {n: i for i, n in enumerate(names)}
    rows = np.zeros((4, len(names)))
    place = {"F2": 0.0, "L": 10.0, "F0": 11.0, "F1": 20.0}  # L-F0 at 1 m
    for row in rows:
        for v, x in place.items():
            row[col[f"{v}.plant_x"]] = x
    rows[2, col["F1.plant_x"]] = 1.0  # step 2: F2-F1 at 1 m too, later
    rows[3, col["F1.plant_x"]] = 12.0  # step 3: F0-F1 at 1 m as well as L-F0
    observer = metrics()
    _fly(master, names, observer, rows, in_c=in_c)
    closest = observer.result()["min_distance"]
    assert closest == {"distance": 1.0, "pair": ["L", "F0"], "time": 0.0}
    rows[0, col["F0.plant_x"]] = 30.0  # now the first 1 m is at step 2, two pairs at 3
    rows[1, col["F0.plant_x"]] = 30.0
    rows[2, col["F0.plant_x"]] = 30.0
    observer = metrics()
    _fly(master, names, observer, rows, in_c=in_c)
    assert observer.result()["min_distance"] == {"distance": 1.0, "pair": ["F2", "F1"],
                                                 "time": 0.02}
    rows[2, col["F1.plant_x"]] = 20.0  # only step 3 at 1 m: F1-L (sorted first in x) and
    rows[3, col["F1.plant_x"]] = 9.0  # L-F0, the first pair in the vehicles' order
    observer = metrics()
    _fly(master, names, observer, rows, in_c=in_c)
    assert observer.result()["min_distance"] == {"distance": 1.0, "pair": ["L", "F0"],
                                                 "time": 0.03}


def test_a_run_a_block_ended_before_the_settle_time_has_statistics_of_its_last_step():
    master, names, metrics = _setup(1, [], settle=5.0)
    rows = _signals(np.random.default_rng(2), names, 20, grid=False)
    observer = metrics()
    _fly(master, names, observer, rows, in_c=True)
    assert observer.result()["followers"]["F0"]["rms_after_settle"] is None
    m = observer.result(settle_at_end=True)["followers"]["F0"]
    assert m["rms_after_settle"] == m["max_after_settle"] == m["final_error_norm"]
    assert not math.isnan(m["final_error_norm"])
