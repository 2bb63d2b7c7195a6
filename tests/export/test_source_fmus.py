"""The source FMUs driven by fmpy give the Python blocks' outputs bit for bit.

One FMU per block kind and FMI version is built per test session with a layout that
carries every shipped scenario's blocks and the random configurations; each configuration
is set as parameters of that FMU and stepped at its h, the outputs after each doStep to
t_k (and after initialization, at t0) compared with the Python block's output at t_k as
bits. A block's own FMU (its exact layout, its values as defaults) is checked too.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from cosim_formation.blocks import (
    CommandGenerator,
    CommandStream,
    Constant,
    FormationGeometry,
    InputDisturbance,
    OutputDisturbance,
    Ramp,
    Sine,
    Step,
    TimeFunction,
    Waypoints,
)
from cosim_formation.blocks.sources import spec as sf
from cosim_formation.blocks.sources.layout import TermSlot
from cosim_formation.blocks.sources.parameters import (
    constant_parameters,
    functions_parameters,
    schedule_parameters,
)
from cosim_formation.errors import ExportError
from cosim_formation.export.block_fmu import build_block_fmu, build_block_fmu_of
from cosim_formation.master import Block

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))
GENERIC = (TermSlot("step"), TermSlot("step"), TermSlot("ramp"), TermSlot("sine"),
           TermSlot("waypoints", 4), TermSlot("ramp"), TermSlot("step"))
FOLLOWERS = ("follower1", "follower2")
ROWS = 4
VERSIONS = (2, 3)
SPECS = {
    "command": lambda: sf.command_spec([GENERIC] * 3),
    "stream": lambda: sf.command_stream_spec([GENERIC] * 3),
    "input": lambda: sf.input_disturbance_spec([GENERIC] * 4),
    "output": lambda: sf.output_disturbance_spec([GENERIC] * 3),
    "formation": lambda: sf.formation_spec(FOLLOWERS, ROWS),
    "constant": lambda: sf.constant_spec(6, "m"),
}


def build(kind: str, version: int, path: Path) -> Path:
    spec = sf.core_spec(SPECS[kind](), identifier=f"Source_{kind}")
    return build_block_fmu(spec, path, fmi_version=version)


@pytest.fixture(scope="session")
def source_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, int], Path]:
    """Every source FMU kind in FMI 2.0 and 3.0, built once per test session."""
    out = tmp_path_factory.mktemp("source_fmus")
    return {(kind, v): build(kind, v, out / f"{kind}{v}.fmu")
            for kind in SPECS for v in VERSIONS}


# --- an fmpy instance of either version -----------------------------------------------
class Instance:
    """An initialised Co-Simulation instance; FMI 2.0 and 3.0 behind one interface."""

    def __init__(self, path: Path, version: int, start: Mapping[str, float], t0: float,
                 unzipdir: str) -> None:
        md = fmpy.read_model_description(str(path))
        self.refs = {v.name: v.valueReference for v in md.modelVariables}
        self.version = version
        try:
            self._start(md, start, t0, unzipdir)
        except Exception:
            if hasattr(self, "fmu"):
                self.fmu.freeInstance()
            raise

    def _start(self, md, start: Mapping[str, float], t0: float, unzipdir: str) -> None:
        if self.version == 2:
            self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                                 modelIdentifier=md.coSimulation.modelIdentifier,
                                 instanceName="source")
            self.fmu.instantiate()
            self.fmu.setupExperiment(startTime=t0)
            self.set(start)
            self.fmu.enterInitializationMode()
        else:
            self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                                 modelIdentifier=md.coSimulation.modelIdentifier,
                                 instanceName="source")
            self.fmu.instantiate()
            self.set(start)
            self.fmu.enterInitializationMode(startTime=t0)
        self.fmu.exitInitializationMode()

    def set(self, values: Mapping[str, float]) -> None:
        refs = [self.refs[n] for n in values]
        if self.version == 2:
            self.fmu.setReal(refs, list(values.values()))
        else:
            self.fmu.setFloat64(refs, list(values.values()))

    def get(self, names: list[str]) -> np.ndarray:
        refs = [self.refs[n] for n in names]
        got = self.fmu.getReal(refs) if self.version == 2 else self.fmu.getFloat64(refs)
        return np.array(got, dtype=float)

    def step(self, t: float, dt: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)


@contextmanager
def instance(path: Path, version: int, start: Mapping[str, float], t0: float = 0.0
             ) -> Iterator[Instance]:
    unzipdir = tempfile.mkdtemp(prefix="source-fmu-")
    fmpy.extract(str(path), unzipdir)
    try:
        inst = Instance(path, version, start, t0, unzipdir)
        try:
            yield inst
            inst.fmu.terminate()
        finally:
            inst.fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


def logged(capsys: pytest.CaptureFixture[str]) -> str:
    """What the FMU logged (fmpy prints it, to stdout or, with a logger set up, stderr)."""
    captured = capsys.readouterr()
    return captured.out + captured.err


def bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float).view(np.uint64)


# --- the Python blocks, bound to plain arrays -----------------------------------------
def elements(port: str, n: int) -> list[str]:
    return [f"{port}[{i + 1}]" for i in range(n)]


def python_block(kind: str, config: dict):
    """The Python block of a configuration, bound; and its inputs' array (or None)."""
    if kind == "command":
        block, ports, inputs = CommandGenerator("b", axes=config["functions"]), {"r": 3}, {}
    elif kind == "stream":
        block, ports, inputs = CommandStream("b", axes=config["functions"]), {"c": 6}, {}
    elif kind == "input":
        block = InputDisturbance("b", channels=config["functions"])
        ports, inputs = {"u_out": 4}, {"u_in": np.zeros(4)}
    elif kind == "output":
        block = OutputDisturbance("b", axes=config["functions"])
        ports, inputs = {"x_out": 12, "y_out": 3}, {"x_in": np.zeros(12)}
    else:
        block = FormationGeometry("b", schedule=config["schedule"])
        ports, inputs = {f: 3 for f in FOLLOWERS}, {}
    outputs = {p: np.zeros(n) for p, n in ports.items()}
    block.bind(inputs, outputs)
    names = [name for p, n in ports.items() for name in elements(p, n)]
    input_names = [name for p, a in inputs.items() for name in elements(p, a.size)]
    return block, outputs, inputs, names, input_names


def fmu_start(kind: str, config: dict) -> dict[str, float]:
    h = config["h"]
    if kind == "formation":
        return schedule_parameters(config["schedule"], FOLLOWERS, step=h, rows=ROWS)
    names = {"input": sf.CHANNELS}.get(kind, sf.AXES)
    layout = [GENERIC] * len(names)
    return {"h": h, **functions_parameters(config["functions"], names=names, layout=layout)}


def fly(path: Path, version: int, kind: str, config: dict, ks: list[int],
        rng: np.random.Generator) -> int:
    """Step FMU and block through the grid points ``ks``; assert equal bits; count them."""
    h, t0 = config["h"], config["t0"]
    block, outputs, inputs, names, input_names = python_block(kind, config)
    block.start(t0)
    compared = 0
    with instance(path, version, fmu_start(kind, config), t0) as fmu:
        for i, k in enumerate(ks):
            t = t0 + k * h  # the master's t_k
            if i:
                t_prev = t0 + ks[i - 1] * h
                fmu.step(t_prev, t - t_prev)
            for _ in range(2 if inputs else 1):  # feedthrough: a new input shows at once
                for a in inputs.values():
                    a[...] = rng.normal(size=a.size) * 10.0 ** rng.integers(-3, 3)
                if inputs:
                    fmu.set(dict(zip(input_names, np.concatenate(list(inputs.values())),
                                     strict=True)))
                block.output(t)
                expected = np.concatenate(list(outputs.values()))
                got = fmu.get(names)
                assert np.array_equal(bits(got), bits(expected)), (kind, version, k, t,
                                                                    got - expected)
                compared += 1
    return compared


# --- random configurations ------------------------------------------------------------
def random_term(slot: TermSlot, rng: np.random.Generator, grid: list[float]):
    def when() -> float:  # a grid point, near one, or anywhere
        t = float(rng.choice(grid))
        return [t, t + 3e-10, t - 3e-10, float(rng.uniform(0.0, grid[-1]))][rng.integers(4)]

    kind = slot.kind
    if kind == "step":
        duration = None if rng.random() < 0.5 else float(rng.choice(grid[1:]) - grid[0])
        return Step(float(rng.normal()), when(), duration)
    if kind == "ramp":
        start = when()
        stop = None if rng.random() < 0.5 else start + float(rng.uniform(0.0, grid[-1]))
        return Ramp(float(rng.normal()), start, stop)
    if kind == "sine":
        return Sine(float(rng.normal()), float(rng.uniform(0.0, 5.0)),
                    float(rng.uniform(-3, 3)), float(rng.normal()), when())
    n = int(rng.integers(1, slot.knots + 1))
    times = np.sort(rng.choice(grid, size=n, replace=False))
    return Waypoints(tuple(float(x) for x in times), tuple(rng.normal(size=n).tolist()))


def random_function(rng: np.random.Generator, grid: list[float]) -> TimeFunction:
    return TimeFunction(tuple(random_term(s, rng, grid) for s in GENERIC if rng.random() < 0.6))


def random_schedule(rng: np.random.Generator, grid: list[float]):
    n = int(rng.integers(1, ROWS + 1))
    switches = sorted(rng.choice(grid[1:], size=n - 1, replace=False).tolist())
    times = [0.0, *(t + float(rng.choice([0.0, 3e-10, -3e-10])) for t in switches)]
    schedule = [(times[0], {f: rng.normal(size=3).tolist() for f in FOLLOWERS})]
    for t in times[1:]:
        names = [f for f in FOLLOWERS if rng.random() < 0.7]
        schedule.append((t, {f: rng.normal(size=3).tolist() for f in names}))
    return schedule


def random_config(kind: str, rng: np.random.Generator, steps: int) -> dict:
    h = float(rng.choice([0.01, 0.02, 0.05, 0.1]))
    t0 = float(rng.choice([0.0, 0.0, 0.3, 1.7]))
    grid = [t0 + k * h for k in range(steps + 1)]
    n = {"input": 4, "output": 3}.get(kind, 3)
    config = {"h": h, "t0": t0, "functions": [random_function(rng, grid) for _ in range(n)]}
    if kind == "formation":
        config["schedule"] = random_schedule(rng, grid)
    return config


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("kind", ["command", "stream", "input", "output", "formation"])
def test_random_configurations_give_the_python_blocks_outputs_bit_for_bit(
        source_fmus, kind, version):
    rng = np.random.default_rng([19, VERSIONS.index(version), len(kind)])
    steps = 80
    compared = 0
    for _ in range(6):
        config = random_config(kind, rng, steps)
        compared += fly(source_fmus[kind, version], version, kind, config,
                        list(range(steps + 1)), rng)
    assert compared >= 6 * (steps + 1)


def test_the_constant_fmu_writes_its_values(source_fmus):
    value = [0.5, -1.25, 3e-300, -0.0, 7.0, 1e300]
    for version in VERSIONS:
        with instance(source_fmus["constant", version], version,
                      constant_parameters(value)) as fmu:
            names = elements("y", 6)
            assert np.array_equal(bits(fmu.get(names)), bits(np.array(value)))
            fmu.step(0.0, 0.5)
            assert np.array_equal(bits(fmu.get(names)), bits(np.array(value)))


# --- the shipped scenarios ------------------------------------------------------------
def load(path: Path):
    from cosim_formation.scenario.loader import read_toml, validate

    return validate(read_toml(path), source=str(path))


def source_blocks(path: Path, fmu_dir: Path) -> Iterator[tuple[str, Block]]:
    """Every source block of a scenario's built diagram, as (kind, block)."""
    from cosim_formation.scenario.builder import build as build_flight
    from cosim_formation.scenario.loader import load_scenario

    flight = build_flight(load_scenario(path, fmu_dirs=[fmu_dir]))
    kinds = {CommandGenerator: "command", CommandStream: "stream",
             FormationGeometry: "formation", InputDisturbance: "input",
             OutputDisturbance: "output"}
    for block in flight.blocks.values():
        kind = kinds.get(type(block))
        if kind is not None:
            yield kind, block


def config_of(kind: str, block: Block, h: float) -> dict:
    """The configuration (h, t0, functions or schedule) of a scenario's block."""
    if kind == "formation":
        assert isinstance(block, FormationGeometry)
        return {"h": h, "t0": 0.0, "schedule": block.schedule()}
    functions = block.channels if kind == "input" else block.axes  # type: ignore[attr-defined]
    return {"h": h, "t0": 0.0, "functions": list(functions)}


def grid_points(config: dict, steps: int) -> list[int]:
    """Every step within 3 of a switch time, the first 50, every 100th, the last."""
    h, times = config["h"], set()
    for f in config.get("functions", []):
        times.update(f.switch_times())
    times.update(t for t, _ in config.get("schedule", []))
    ks = set(range(min(50, steps + 1))) | set(range(0, steps + 1, 100)) | {steps}
    for t in times:
        k = round(t / h)
        ks.update(j for j in range(k - 3, k + 4) if 0 <= j <= steps)
    return sorted(ks)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_shipped_scenario_gives_the_python_blocks_outputs(source_fmus, plant_fmus,
                                                                path):
    sc = load(path)
    rng = np.random.default_rng(7)
    assert [f.name for f in sc.followers] == list(FOLLOWERS)
    flown = 0
    for kind, block in source_blocks(path, plant_fmus["LinearHover"].parent):
        config = config_of(kind, block, sc.simulation.step)
        if kind in ("input", "output") and not any(f.terms for f in config["functions"]):
            continue
        ks = grid_points(config, sc.steps)
        for version in VERSIONS:
            fly(source_fmus[kind, version], version, kind, config, ks, rng)
        flown += 1
    assert flown >= 2  # the command and the formation at least


def test_a_blocks_own_fmu_at_every_step_of_a_flight(tmp_path, plant_fmus):
    """The command of Fig. 9 (waypoints, a held ramp): its exact layout, its values."""
    path = REPO / "scenarios" / "paper-fig9-extended.toml"
    sc = load(path)
    h = sc.simulation.step
    block = next(b for kind, b in source_blocks(path, plant_fmus["LinearHover"].parent)
                 if kind == "command")
    fmu = build_block_fmu_of(block, tmp_path / "Command.fmu", step=h, fmi_version=3)
    config = {"h": h, "t0": 0.0, "functions": list(block.axes)}  # type: ignore[attr-defined]
    copy, outputs, _, names, _ = python_block("command", config)
    copy.start(0.0)
    with instance(fmu, 3, {}) as inst:  # the start values are the block's
        for k in range(0, sc.steps + 1):
            if k:
                inst.step((k - 1) * h, h)
            copy.output(k * h)
            assert np.array_equal(bits(inst.get(names)), bits(outputs["r"])), k


def test_build_block_fmu_of_gives_the_blocks_own_fmu(tmp_path):
    sc = load(REPO / "scenarios" / "paper-fig6-geometry-switch.toml")
    schedule = [(0.0, dict(sc.formation.separation))]
    schedule += [(s.time, dict(s.separation)) for s in sc.formation.switches]
    h = 0.5
    block, outputs, _, names, _ = python_block("formation", {"schedule": schedule})
    path = build_block_fmu_of(block, tmp_path / "Formation.fmu", step=h, fmi_version=3)
    block.start(0.0)
    with instance(path, 3, {}) as fmu:
        for k in range(81):
            if k:
                fmu.step((k - 1) * h, h)
            block.output(k * h)
            expected = np.concatenate(list(outputs.values()))
            assert np.array_equal(bits(fmu.get(names)), bits(expected)), k
    constant = Constant("c", value=[1.5, -2.0], unit="m")
    path = build_block_fmu_of(constant, tmp_path / "Constant.fmu", step=h, identifier="Zero")
    with instance(path, 2, {}) as fmu:
        assert fmu.get(elements("y", 2)).tolist() == [1.5, -2.0]
    with pytest.raises(ExportError, match="has no C core"):
        build_block_fmu_of(Block("b"), tmp_path / "b.fmu", step=h)


# --- time, feedthrough, structure, state ----------------------------------------------
def test_time_after_a_step_is_the_grid_point_or_the_importers_sum(source_fmus):
    ramp = {"h": 0.0, "t0": 0.0, "functions": [TimeFunction((Ramp(1.0),)), TimeFunction(),
                                               TimeFunction()]}
    for h, expected in ((0.1, 7 * 0.1), (0.0, 0.1 + 0.6)):
        start = {**fmu_start("command", ramp), "h": h}
        with instance(source_fmus["command", 3], 3, start) as fmu:
            fmu.step(0.0, 0.1)
            fmu.step(0.1, 0.6)
            assert fmu.get(["r[1]"])[0] == expected  # r = t
    assert 7 * 0.1 != 0.1 + 0.6


def test_a_step_off_the_grid_is_refused(source_fmus, capsys):
    with instance(source_fmus["command", 2], 2, {"h": 0.1}) as fmu, \
            pytest.raises(Exception, match="fmi2DoStep"):
        fmu.step(0.0, 0.05)
    assert "not on the grid" in logged(capsys)


def test_model_structure_declares_the_feedthrough(source_fmus):
    for version in VERSIONS:
        md = fmpy.read_model_description(str(source_fmus["output", version]))
        deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
        assert deps["x_out[3]"] == ["x_in[3]"] and deps["y_out[2]"] == ["x_in[3]"]
        md = fmpy.read_model_description(str(source_fmus["input", version]))
        assert {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs} == \
            {f"u_out[{i}]": [f"u_in[{i}]"] for i in range(1, 5)}
        md = fmpy.read_model_description(str(source_fmus["command", version]))
        assert all(u.dependencies == [] for u in md.outputs)


# --- bad input ------------------------------------------------------------------------
@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize(("kind", "name", "value", "says"), [
    ("command", "x__1__duration", -1.0, "must be >= 0"),
    ("command", "y__4__omega", -2.0, "must be >= 0"),
    ("command", "z__5__times[3]", -5.0, "must be after the knot before it"),
    ("command", "x__3__stop", -1.0, "must be >= the ramp's start"),
    ("command", "x__1__value", math.nan, "must be finite"),
    ("command", "h", -0.01, "must be finite and >= 0"),
    ("input", "u2__1__value", math.inf, "must be finite"),
    ("formation", "time[3]", 0.0, "must be after the row before it"),
])
def test_a_bad_parameter_is_refused_at_exit_initialization(
        source_fmus, capsys, version, kind, name, value, says):
    start = {"x__3__start": 0.0} if name == "x__3__stop" else {}
    start |= {"time[2]": 1.0} if kind == "formation" else {}
    with pytest.raises(Exception, match="ExitInitializationMode"), \
            instance(source_fmus[kind, version], version, {**start, name: value}):
        pass
    out = logged(capsys)
    assert f"parameter {name} = " in out and says in out


def test_bad_layouts_and_values_raise_export_errors_naming_the_key(tmp_path):
    with pytest.raises(ExportError, match="term kind 'cosine'"):
        TermSlot("cosine")
    with pytest.raises(ExportError, match="knots"):
        TermSlot("waypoints")
    with pytest.raises(ExportError, match="expected 3 function layouts"):
        sf.command_spec([GENERIC])
    constant = sf.core_spec(sf.constant_spec(2), identifier="Constant")
    with pytest.raises(ExportError, match="fmi_version must be 2 or 3"):
        build_block_fmu(constant, tmp_path / "c.fmu", fmi_version=1)
    with pytest.raises(ExportError, match=r"no parameter or input named \['nope'\]"):
        build_block_fmu(constant, tmp_path / "c.fmu", start={"nope": 1.0})
    with pytest.raises(ExportError, match="followers must be distinct"):
        sf.formation_spec(["a", "a"], 2)
    sine = TimeFunction((Sine(1.0, 1.0),))
    steps_only = [(TermSlot("step"), TermSlot("ramp"))] * 3
    with pytest.raises(ExportError, match=r"block 'c', x: the terms \['sine'\] do not fit"):
        functions_parameters([sine, TimeFunction(), TimeFunction()], names=sf.AXES,
                             layout=steps_only, where=["block 'c', x", "y", "z"])
    schedule = [(0.0, {f: [0.0, 1.0, 0.0] for f in FOLLOWERS}), (5.0, {})]
    with pytest.raises(ExportError, match=r"block 'f': 2 rows"):
        schedule_parameters(schedule, FOLLOWERS, step=0.01, rows=1, where="block 'f'")
    with pytest.raises(ExportError, match=r"command\.y\[0\]\.duration"):
        functions_parameters([TimeFunction((Step(1.0, 0.0, -1.0),))], names=["y"],
                             where=["command.y"])
    assert not list(tmp_path.iterdir())  # nothing written
