"""The compiled step loop flies like the master's plain loop: rows, statistics, failures.

The plain loop (the engine ``"plain"``) is the reference. The loop's kernels sum
in the order of their terms; the controllers' gain products in the plain loop are
OpenBLAS's (``np.dot`` / ``np.matmul``: other orders, fused multiply-adds), so a run's
values may differ in the last bits: by at most :data:`TOLERANCE` relative to
max(1, |x|). Everything whose arithmetic is the same (command, formation, the channel's
bookkeeping and statistics, the rows' times, the failing step) is compared exactly.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from cosim_formation.master import BlockFailedError, Master, Recorder
from cosim_formation.master.observers import FiniteCheck, ProgressBar, WallTimeBudget
from cosim_formation.policy import ENV as POLICY_ENV
from cosim_formation.scenario.builder import build
from cosim_formation.scenario.flying import observers_for
from cosim_formation.scenario.formations import formation_scenario
from cosim_formation.scenario.loader import scenario_from_data

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))
#: shipped scenarios with a block that has no kernel (none: every one takes the loop)
PLAIN: set[str] = set()
#: largest difference between the loops, relative to max(1, |x|)
TOLERANCE = 1e-12


def engine(monkeypatch, mode: str) -> None:
    """``"on"``: the compiled loop (the default engine); ``"off"``: the plain loop."""
    monkeypatch.setenv(POLICY_ENV["engine"], "compiled" if mode == "on" else "plain")


def load(data: dict, fmu_dir: Path, where: Path):
    return scenario_from_data(data, path=where, source=where.name, fmu_dirs=[fmu_dir])


def fly(loaded, monkeypatch, mode: str, *, observers=None, check=False):
    """Run a scenario's diagram with the loop on or off; (result, master, flight, error)."""
    engine(monkeypatch, mode)
    flight = build(loaded)
    sim = loaded.scenario.simulation
    chosen = observers_for(loaded, flight) if observers is None else observers()
    master = Master(flight.diagram, step=sim.step, observers=chosen, check_finite=check,
                    recorder=Recorder(flight.recorded_ports, every=sim.record_every),
                    algorithm=sim.algorithm)
    try:
        return master.run(sim.stop_time), master, flight, None
    except BlockFailedError as exc:
        return exc.result, master, flight, exc


def assert_same_channel_state(fast, plain) -> None:
    """Two channel states: values within the tolerance, everything else the same."""
    def close(a, b):
        scale = np.maximum(1.0, np.abs(b))
        return a.shape == b.shape and bool(np.all(np.abs(a - b) <= TOLERANCE * scale))

    assert fast.rng.bit_generator.state == plain.rng.bit_generator.state
    assert all(close(a, b) for a, b in zip(fast.held, plain.held, strict=True))
    assert all(close(a, b) for a, b in zip(fast.samples, plain.samples, strict=True))
    for name in ("stamp", "via", "accept_from"):
        assert all(np.array_equal(a, b) for a, b in
                   zip(getattr(fast, name), getattr(plain, name), strict=True)), name
    for a, b in zip(fast.rings, plain.rings, strict=True):
        assert np.array_equal(a.ok, b.ok) and np.array_equal(a.stamp, b.stamp)
        assert close(a.value, b.value)
    assert np.array_equal(fast.counts, plain.counts)
    assert np.array_equal(fast.relayed_steps, plain.relayed_steps)
    assert fast.route_key == plain.route_key


def assert_same_flight(fast, plain, fast_flight, plain_flight) -> None:
    assert fast.columns == plain.columns
    assert fast.time.tobytes() == plain.time.tobytes()
    scale = np.maximum(1.0, np.abs(plain.values))
    assert np.all(np.abs(fast.values - plain.values) <= TOLERANCE * scale)
    for name in plain.ports:  # the sources' values are the same bits
        if name.startswith(("command.", "formation.")):
            assert fast[name].tobytes() == plain[name].tobytes(), name
    if plain_flight.channel is not None:
        assert fast_flight.channel.statistics() == plain_flight.channel.statistics()
        assert_same_channel_state(fast_flight.channel.get_state(),
                                  plain_flight.channel.get_state())


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_shipped_scenario_flies_as_in_the_plain_loop(path, plant_fmus, monkeypatch):
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    loaded = load(data, plant_fmus["LinearHover"].parent, path)
    fast, master, fast_flight, error = fly(loaded, monkeypatch, "on")
    assert error is None
    assert master.compiled == (path.stem not in PLAIN)
    plain, master, plain_flight, _ = fly(loaded, monkeypatch, "off")
    assert not master.compiled
    assert_same_flight(fast, plain, fast_flight, plain_flight)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_formations_with_loss_fly_as_in_the_plain_loop(seed, plant_fmus, monkeypatch,
                                                              tmp_path):
    """Random shapes, links, relay, loss, send rates, down windows and disturbances."""
    rng = np.random.default_rng(seed)
    data = formation_scenario(
        shape=str(rng.choice(["v", "line", "grid"])), followers=int(rng.integers(2, 6)),
        topology=str(rng.choice(["star", "chain", "mesh"])),
        relay=str(rng.choice(["shortest", "newest", "none"])), stop_time=4.0,
        plant="LinearHover.fmu", seed=seed)
    for link in data["links"]:
        link["loss"] = float(rng.choice([0.0, 0.3, 0.7]))
        if rng.random() < 0.4:
            link["rate"] = 50.0
        if rng.random() < 0.4:
            start = float(rng.uniform(0.5, 2.0))
            link["down"] = [{"start": round(start, 2), "end": round(start + 1.0, 2)}]
    names = [v["name"] for v in data["vehicles"]]
    data["disturbances"] = {
        "input": [{"vehicle": names[-1], "value": [0.01, 0.0, 0.02, 0.0], "start": 1.0}],
        "output": [{"vehicle": names[1], "value": [0.05, 0.1, 0.0], "start": [0.5, 1.5, 0.0]}]}
    data["command"] = {"x": [{"kind": "sine", "amplitude": 0.1, "omega": 2.0}],
                       "y": [{"kind": "ramp", "slope": 0.02}], "z": [{"kind": "step",
                                                                     "value": 0.3}]}
    loaded = load(data, plant_fmus["LinearHover"].parent, tmp_path / "random.toml")
    fast, master, fast_flight, error = fly(loaded, monkeypatch, "on", check=True)
    assert error is None and master.compiled
    plain, _, plain_flight, _ = fly(loaded, monkeypatch, "off", check=True)
    assert_same_flight(fast, plain, fast_flight, plain_flight)
    lost = sum(s["lost"] for link in plain_flight.channel.statistics()["links"].values()
               for s in link.values())
    assert lost > 0 or all(k.get("loss", 0.0) == 0.0 for k in data["links"])


def test_a_campaign_size_seed_keeps_the_channel_in_c(plant_fmus, monkeypatch, tmp_path):
    """A campaign's runs draw seeds up to 2**63: the channel still steps in C, as exact."""
    data = formation_scenario(shape="v", followers=3, topology="chain", relay="shortest",
                              stop_time=3.0, plant="LinearHover.fmu", seed=2**63 - 1)
    for link in data["links"]:
        link["loss"] = 0.5
    loaded = load(data, plant_fmus["LinearHover"].parent, tmp_path / "seeded.toml")
    fast, master, fast_flight, error = fly(loaded, monkeypatch, "on", check=True)
    assert error is None and master.compiled
    channel = master.provenance.blocks["channel"]
    assert channel["path"] == "compiled" and "channel_core.c" in channel["form"]
    assert channel["seed"] == 2**63 - 1
    plain, _, plain_flight, _ = fly(loaded, monkeypatch, "off", check=True)
    assert_same_flight(fast, plain, fast_flight, plain_flight)


def table1(plant_fmus, **simulation) -> object:
    data = tomllib.loads((REPO / "scenarios" / "paper-table1.toml").read_text("utf-8"))
    data["simulation"].update(simulation)
    data["report"]["settle_time"] = 0.0
    return load(data, plant_fmus["LinearHover"].parent, REPO / "scenarios" / "table1.toml")


def test_the_switch_gauss_seidel_and_a_check_in_python_keep_the_plain_loop(plant_fmus,
                                                                          monkeypatch):
    loaded = table1(plant_fmus, stop_time=3.0)
    _, master, _, _ = fly(loaded, monkeypatch, "off")
    assert not master.compiled
    flight = build(loaded)

    class Watcher(FiniteCheck):  # a check of its own: called from Python at every step
        def step(self, k, t):
            super().step(k, t)

    engine(monkeypatch, "on")
    master = Master(flight.diagram, step=0.01, observers=[Watcher()])
    master.run(3.0)
    assert not master.compiled
    master = Master(flight.diagram, step=0.01, algorithm="gauss-seidel")
    master.run(3.0)
    assert not master.compiled


def test_the_model_prediction_is_called_from_python_in_a_hybrid_loop(plant_fmus,
                                                                     monkeypatch):
    """The model prediction has no kernel: the loop hands its calls to Python."""
    path = REPO / "scenarios" / "paper-table1-compensated.toml"
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    data["design"]["compensation"] = "model"
    data["simulation"]["stop_time"] = 5.0
    data["report"]["settle_time"] = 0.0
    for link in data["links"]:
        for key in ("delay_states", "delay_outputs"):
            link[key] = min(link[key], 1.0)
    loaded = load(data, plant_fmus["LinearHover"].parent, path)
    fast, master, fast_flight, error = fly(loaded, monkeypatch, "on")
    assert error is None and master.compiled
    assert any(type(b).__name__ == "LeaderPrediction"
               for b in fast_flight.diagram.blocks.values())
    plain, _, plain_flight, _ = fly(loaded, monkeypatch, "off")
    assert_same_flight(fast, plain, fast_flight, plain_flight)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_signal_that_is_not_finite_stops_at_the_same_step(plant_fmus, monkeypatch):
    """A controller gain of 1e200 overflows: the finite check fails as in the plain loop."""
    loaded = table1(plant_fmus, stop_time=5.0)
    runs = {}
    for mode in ("on", "off"):
        engine(monkeypatch, mode)
        flight = build(loaded)
        flight.diagram.blocks["leader__ctrl"].K[...] *= 1e200
        flight.diagram.blocks["leader__ctrl"].KE[...] *= 1e200
        master = Master(flight.diagram, step=0.01, check_finite=True,
                        recorder=Recorder(flight.recorded_ports))
        with pytest.raises(BlockFailedError) as caught:
            master.run(5.0)
        runs[mode] = caught.value, master.compiled
    (fast, compiled), (plain, _) = runs["on"], runs["off"]
    assert compiled
    assert str(fast) == str(plain) and "not finite" in str(fast)
    assert (fast.step, fast.phase, fast.block) == (plain.step, plain.phase, plain.block)
    assert len(fast.result) == len(plain.result) == fast.step


def test_the_flight_envelope_stops_at_the_same_step(plant_fmus, monkeypatch):
    data = tomllib.loads((REPO / "scenarios" / "paper-table1.toml").read_text("utf-8"))
    data["simulation"].update(stop_time=20.0, envelope={"position": 0.35})
    loaded = load(data, plant_fmus["LinearHover"].parent, REPO / "scenarios" / "e.toml")
    fast, master, _, fast_error = fly(loaded, monkeypatch, "on")
    assert master.compiled
    plain, _, _, plain_error = fly(loaded, monkeypatch, "off")
    assert fast_error is not None and plain_error is not None
    assert str(fast_error) == str(plain_error) and "envelope" in str(fast_error)
    assert fast_error.step == plain_error.step > 0
    assert fast.time.tobytes() == plain.time.tobytes()


def test_python_observers_run_at_their_period(plant_fmus, monkeypatch):
    class Bar:
        def __init__(self):
            self.moves, self.closed = [], False

        def update(self, n):
            self.moves.append(n)

        def close(self):
            self.closed = True

    loaded = table1(plant_fmus, stop_time=3.0)
    bars = {}
    for mode in ("on", "off"):
        bar = Bar()
        _, master, _, error = fly(loaded, monkeypatch, mode,
                                  observers=lambda bar=bar: [ProgressBar(bar, period=7)])
        assert error is None and master.compiled == (mode == "on")
        bars[mode] = bar
    assert bars["on"].moves == bars["off"].moves and sum(bars["on"].moves) == 294
    assert bars["on"].closed
    _, master, _, error = fly(loaded, monkeypatch, "on",
                              observers=lambda: [WallTimeBudget(1e-12, period=50)])
    assert master.compiled and error is not None and "wall-time budget" in str(error)
    assert error.step == 0 and len(error.result) == 0


def test_recorded_rows_span_chunks_and_decimate(plant_fmus, monkeypatch):
    """Rows every 3rd step over more steps than one recorder chunk."""
    from cosim_formation.master import recorder

    monkeypatch.setattr(recorder, "CHUNK_ROWS", 64)
    loaded = table1(plant_fmus, stop_time=12.0, record_every=3)
    results = {}
    for mode in ("on", "off"):
        engine(monkeypatch, mode)
        flight = build(loaded)
        rec = Recorder(flight.recorded_ports, every=3)
        master = Master(flight.diagram, step=0.01, recorder=rec, check_finite=True)
        def attach(*args, _attach=rec.attach, **kwargs):
            kwargs["expected_rows"] = 50  # a first chunk smaller than the run's rows
            _attach(*args, **kwargs)
        rec.attach = attach
        results[mode] = master.run(12.0), flight
    (fast, ff), (plain, pf) = results["on"], results["off"]
    assert len(fast) == 401
    assert_same_flight(fast, plain, ff, pf)


def test_the_checks_integer_limits_are_finite_and_within_bounds() -> None:
    from cosim_formation.loop.runner import limits

    rng = np.random.default_rng(7)
    x = np.concatenate([rng.normal(scale=10.0, size=200), [np.nan, np.inf, -np.inf, 0.0,
                                                           -0.0, 5e-324, 1.7e308, -1.7e308]])
    bounds = np.concatenate([rng.choice([0.5, 3.0, 30.0, np.inf], size=200),
                             [np.inf, np.inf, 1.0, 0.0, -0.0, 0.0, np.inf, 1e308]])
    for b in (bounds, np.full(x.shape, np.inf), np.where(bounds > 10, -1.0, bounds),
              np.where(bounds > 10, np.nan, bounds)):
        with np.errstate(invalid="ignore"):
            expected = np.isfinite(x) & (np.abs(x) <= b)
        magnitude = np.abs(x).view(np.int64)
        assert np.array_equal(magnitude <= limits(b), expected)


def test_without_a_compiler_the_plain_loop_runs(plant_fmus, monkeypatch, tmp_path):
    from cosim_formation.native import toolchain

    monkeypatch.setattr(toolchain, "_loaded", {})
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setenv("COSIM_FORMATION_CACHE_DIR", str(tmp_path / "cache"))
    loaded = table1(plant_fmus, stop_time=3.0)
    result, master, _, error = fly(loaded, monkeypatch, "on")
    assert error is None and not master.compiled and len(result) == 301
    assert "the compiled loop cannot be built here" in master.provenance.reason
    assert "no C compiler found" in master.provenance.reason


def test_a_fallback_is_said_once_on_stderr(plant_fmus, monkeypatch, tmp_path, capsys):
    """README: a path that cannot run falls back to the plain one and says so once."""
    from cosim_formation import policy
    from cosim_formation.native import toolchain

    monkeypatch.setattr(toolchain, "_loaded", {})
    monkeypatch.setattr(policy, "_said", set())
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setenv("COSIM_FORMATION_CACHE_DIR", str(tmp_path / "cache"))
    loaded = table1(plant_fmus, stop_time=3.0)
    capsys.readouterr()
    for _ in range(2):
        _, master, _, error = fly(loaded, monkeypatch, "on")
        assert error is None and not master.compiled
    err = capsys.readouterr().err
    assert err.count("the compiled loop cannot be built here") == 1, err
    assert err.startswith("cosim-formation: ")


def test_the_core_steps_the_blocks_own_rings_in_place(plant_fmus, monkeypatch, tmp_path):
    """The rings of packets in flight exist once: the block's arrays, stepped by the core."""
    import cosim_formation.blocks.channel.kernel as loop_channel

    given = []
    real = loop_channel._ring_storage

    def storage(layout, state, index):
        ok, stamp = real(layout, state, index)
        own = state.rings[index]
        given.append((ok, stamp, ok is own.ok and stamp is own.stamp))
        return ok, stamp

    monkeypatch.setattr(loop_channel, "_ring_storage", storage)
    data = formation_scenario(shape="v", followers=6, topology="star", stop_time=4.0,
                              plant="LinearHover.fmu")
    loaded = load(data, plant_fmus["LinearHover"].parent, tmp_path / "star.toml")
    _, master, flight, error = fly(loaded, monkeypatch, "on")
    assert error is None and master.compiled
    assert given and all(adopted for _, _, adopted in given)
    after = flight.channel.state.rings
    assert all(ring.ok is ok and ring.stamp is st
               for ring, (ok, st, _) in zip(after, given, strict=True))
    assert any(ring.ok.any() for ring in after)  # stepped: packets are in flight
    _, _, plain_flight, _ = fly(loaded, monkeypatch, "off")
    # and what they hold is what the plain loop's channel holds
    assert_same_channel_state(flight.channel.get_state(), plain_flight.channel.get_state())
