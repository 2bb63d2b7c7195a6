"""The channel FMU driven alone by fmpy gives the Python channel's outputs bit for bit.

Each topology is built once; seeded random link configurations (delays whole and not,
loss, send periods, down windows, seeds up to 2**64, the three relay policies, start
times) are then set as parameters of that one FMU and flown against
:class:`cosim_formation.blocks.channel.Channel` in our master with the same random inputs.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import replace
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from cosim_formation.blocks.channel import RELAY_POLICIES, Channel, Link, Stream, from_channel
from cosim_formation.blocks.channel.spec import ChannelTopology, channel_spec, start_values
from cosim_formation.errors import ExportError
from cosim_formation.export.block_fmu import build_block_fmu
from cosim_formation.master import Block, Diagram, Master, Port
from cosim_formation.policy import ExecutionPolicy

PLAIN = ExecutionPolicy(engine="plain")


def build_channel_fmu(topology, path, *, identifier="Channel", start=None, fmi_version=2):
    return build_block_fmu(channel_spec(topology, identifier=identifier), path, start=start,
                           fmi_version=fmi_version)

REPO = Path(__file__).resolve().parents[2]

TOPOLOGIES = {
    # a leader, two followers that relay to each other
    "triangle": ChannelTopology(
        vehicles=("L", "F1", "F2"), streams=(Stream("a", 3, "m"), Stream("b", 2, None)),
        links=(("L", "F1"), ("L", "F2"), ("F1", "F2"), ("F2", "F1")),
        taps=(("F1", "L"), ("F2", "L")), windows=2),
    # the scenario's streams, a leader and a chain of four followers
    "chain": ChannelTopology(
        vehicles=("L", "F1", "F2", "F3", "F4"),
        streams=(Stream("states", 12, None), Stream("outputs", 3, "m")),
        links=(("L", "F1"), ("L", "F2"), ("L", "F3"), ("L", "F4"), ("F1", "F2"),
               ("F2", "F1"), ("F2", "F3"), ("F3", "F2"), ("F3", "F4"), ("F4", "F3")),
        taps=(("F1", "L"), ("F2", "L"), ("F3", "L"), ("F4", "L")), windows=2),
    # two origins tapped, a node that only relays, a node that never sends
    "mesh": ChannelTopology(
        vehicles=("A", "B", "C", "D"), streams=(Stream("s", 2, None),),
        links=(("A", "B"), ("B", "A"), ("A", "C"), ("C", "B"), ("B", "D"), ("C", "D"),
               ("A", "D")),
        taps=(("B", "A"), ("A", "B"), ("D", "A"), ("D", "B"), ("C", "A")), windows=3),
}
CONFIGS = 12
STEPS = 60


@pytest.fixture(scope="module")
def channel_fmus(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("channel_fmu")
    return {key: build_channel_fmu(t, out / f"{key}.fmu", identifier=f"Channel_{key}")
            for key, t in TOPOLOGIES.items()}


class Table(Block):
    """Writes row k of a table at t_k = t0 + k h."""

    def __init__(self, name: str, table: np.ndarray, h: float) -> None:
        super().__init__(name, outputs=[Port("y", (table.shape[1],), None)])
        self.table, self.h = table, h

    def output(self, t: float) -> None:
        self.y["y"][...] = self.table[round((t - self.t0) / self.h)]


def random_config(topology: ChannelTopology, rng: np.random.Generator) -> dict:
    h = float(rng.choice([0.01, 0.02, 0.05, 0.1]))
    links = []
    for s, r in topology.links:
        delays = {st.name: float(rng.choice([0.0, h * rng.integers(1, 6),
                                             h * rng.uniform(0.1, 5.5)]))
                  for st in topology.streams}
        windows = []
        for _ in range(rng.integers(0, topology.windows + 1)):
            a = h * rng.integers(0, STEPS)
            b = np.inf if rng.random() < 0.2 else a + h * rng.uniform(0.5, 20)
            windows.append((float(a), float(b)))
        loss = float(rng.choice([0.0, rng.uniform(0, 1), 1.0], p=[0.4, 0.5, 0.1]))
        links.append(Link(s, r, delays=delays, down=tuple(windows), loss=loss,
                          period=int(rng.choice([1, 1, 2, 3]))))
    initial = {v: {st.name: rng.normal(size=st.size) for st in topology.streams}
               for v in topology.vehicles}
    big = rng.random() < 0.5
    seed = int(rng.integers(0, 2**64, dtype=np.uint64)) if big else int(rng.integers(0, 100))
    return {"links": links, "initial": initial, "step": h, "seed": seed,
            "relay": str(rng.choice(RELAY_POLICIES)),
            "t0": float(rng.choice([0.0, 0.3, 12.0]))}


def inputs_table(topology: ChannelTopology, rng: np.random.Generator, steps: int = STEPS
                 ) -> dict[str, np.ndarray]:
    return {v: rng.normal(size=(steps + 1, topology.total_size)) for v in topology.senders}


def fly_python(topology, config, table):
    channel = Channel("ch", vehicles=topology.vehicles, streams=topology.streams,
                      links=config["links"], taps=topology.taps, initial=config["initial"],
                      step=config["step"], seed=config["seed"], relay=config["relay"])
    return fly_block(channel, topology, table, t0=config["t0"])


def fly_block(channel, topology, table, *, t0):
    steps = len(next(iter(table.values()))) - 1
    diagram = Diagram().add(channel)
    for v, rows in table.items():
        diagram.add(Table(v, rows, channel.h))
        offset = 0
        for st in topology.streams:
            diagram.add(_Slice(f"{v}_{st.name}", offset, st.size, rows.shape[1]))
            diagram.connect(f"{v}.y", f"{v}_{st.name}.x")
            diagram.connect(f"{v}_{st.name}.y", f"{channel.name}.{v}__{st.name}")
            offset += st.size
    master = Master(diagram, step=channel.h, policy=PLAIN)  # the exact Python stepper
    result = master.run(t0 + steps * channel.h, start_time=t0)
    return {name: np.asarray(result[f"{channel.name}.{name}"]).reshape(steps + 1, -1)
            for name in channel.outputs}


class _Slice(Block):
    def __init__(self, name: str, start: int, size: int, width: int) -> None:
        super().__init__(name, inputs=[Port("x", (width,), None)],
                         outputs=[Port("y", (size,), None)], feedthrough=["x"])
        self.cols = slice(start, start + size)

    def output(self, t: float) -> None:
        self.y["y"][...] = self.u["x"][self.cols]


def fly_fmu(path, topology, config, table, *, values=None):
    """Fly the FMU with the inputs of ``table``; ``values`` (default: the config's) set."""
    steps = len(next(iter(table.values()))) - 1
    md = fmpy.read_model_description(str(path))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = tempfile.mkdtemp(prefix="channel-")
    fmpy.extract(str(path), unzipdir)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ch")
    if values is None:
        values = start_values(topology, links=config["links"], initial=config["initial"],
                              step=config["step"], seed=config["seed"],
                              relay=config["relay"])
    outputs = {}
    for r, o in topology.taps:
        for st in topology.streams:
            outputs[f"{r}__{o}__{st.name}"] = [refs[f"{r}__{o}__{st.name}[{e + 1}]"]
                                               for e in range(st.size)]
            outputs[f"{r}__{o}__{st.name}_age"] = [refs[f"{r}__{o}__{st.name}_age"]]
    inputs = {v: [refs[f"{v}__{st.name}[{e + 1}]"] for st in topology.streams
                  for e in range(st.size)] for v in topology.senders}
    got = {name: np.empty((steps + 1, len(vrs))) for name, vrs in outputs.items()}
    fmu.instantiate()
    try:
        t0, h = config["t0"], config["step"]
        fmu.setupExperiment(startTime=t0)
        for name, value in values.items():
            if isinstance(value, int):
                fmu.setInteger([refs[name]], [value])
            else:
                fmu.setReal([refs[name]], [value])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        out_refs = [r for vrs in outputs.values() for r in vrs]
        in_refs = [r for vrs in inputs.values() for r in vrs]
        rows = np.concatenate([table[v] for v in inputs], axis=1) if inputs else None
        flat = np.empty((steps + 1, len(out_refs)))
        for k in range(steps + 1):
            flat[k] = fmu.getReal(out_refs)
            if k == steps:
                break
            fmu.setReal(in_refs, rows[k].tolist())
            fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
        at = 0
        for name, vrs in outputs.items():
            got[name] = flat[:, at:at + len(vrs)]
            at += len(vrs)
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)
    return got


@pytest.mark.parametrize("key", sorted(TOPOLOGIES))
def test_channel_fmu_gives_the_python_channel_bit_for_bit(channel_fmus, key):
    topology = TOPOLOGIES[key]
    rng = np.random.default_rng(["triangle", "chain", "mesh"].index(key) + 1900)
    lossy = 0
    for _ in range(CONFIGS):
        config = random_config(topology, rng)
        table = inputs_table(topology, rng)
        expected = fly_python(topology, config, table)
        got = fly_fmu(channel_fmus[key], topology, config, table)
        lossy += any(0 < k.loss < 1 for k in config["links"])
        for name, values in expected.items():
            # bit for bit
            assert np.array_equal(got[name].view(np.int64), values.view(np.int64)), (
                f"{key} {name} differs from the Python channel; config {config}")
    assert lossy >= CONFIGS // 3


@pytest.mark.parametrize("key", sorted(TOPOLOGIES))
def test_every_variable_has_its_own_value_reference(channel_fmus, key):
    md = fmpy.read_model_description(str(channel_fmus[key]))
    for kind in ("Real", "Integer"):
        refs = [v.valueReference for v in md.modelVariables if v.type == kind]
        assert sorted(refs) == list(range(len(refs)))


def test_the_fmu_refuses_a_step_that_is_not_whole_base_steps(channel_fmus):
    path = channel_fmus["triangle"]
    md = fmpy.read_model_description(str(path))
    unzipdir = tempfile.mkdtemp(prefix="channel-")
    fmpy.extract(str(path), unzipdir)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ch")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        with pytest.raises(Exception, match="fmi2DoStep"):
            fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.015)
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.02)
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)


def test_start_values_refuse_what_the_fmu_cannot_carry():
    topology = TOPOLOGIES["triangle"]
    links = [Link(s, r) for s, r in topology.links]
    with pytest.raises(ExportError, match="seed"):
        start_values(topology, links=links, initial={}, step=0.1, seed=2**64)
    too_many = [Link("L", "F1", down=((0, 1), (2, 3), (4, 5))), *links[1:]]
    with pytest.raises(ExportError, match="3 down windows"):
        start_values(topology, links=too_many, initial={}, step=0.1)
    with pytest.raises(ExportError, match="not the FMU's"):
        start_values(topology, links=links[::-1], initial={}, step=0.1)


def _scenario_channels(plant_fmus):
    """The channel block of every shipped scenario with links, and of 30 followers."""
    from cosim_formation.scenario.builder import _channel
    from cosim_formation.scenario.formations import formation_scenario
    from cosim_formation.scenario.loader import load_scenario, scenario_from_data

    fmu_dirs = [next(iter(plant_fmus.values())).parent]
    loaded = {p.stem: load_scenario(p, fmu_dirs=fmu_dirs)
              for p in sorted((REPO / "scenarios").glob("*.toml"))}
    data = formation_scenario(followers=30, topology="chain", relay="shortest", seed=7)
    loaded["formation-30-chain"] = scenario_from_data(
        data, path=REPO / "scenarios" / "f30.toml", source="f30", fmu_dirs=fmu_dirs)
    return {key: _channel(sc) for key, sc in loaded.items() if sc.scenario.links}


def test_one_channel_fmu_per_topology_flies_every_shipped_scenario(plant_fmus, tmp_path):
    channels = _scenario_channels(plant_fmus)
    assert len(channels) >= 8
    built: dict = {}
    rng = np.random.default_rng(19)
    for key, channel in channels.items():
        topology, values = from_channel(channel)
        windows = [a for k in channel.links for a, _ in k.down]
        # past the last switch of a down window, to see the relay take over
        steps = max([200, *[round(a / channel.h) + 150 for a in windows]])
        table = inputs_table(topology, rng, steps)
        expected = fly_block(channel, topology, table, t0=0.0)
        if topology not in built:
            # built with the scenario's values as start values: nothing is set
            built[topology] = build_channel_fmu(topology, tmp_path / f"{key}.fmu",
                                                start=values)
            values = {}
        got = fly_fmu(built[topology], topology, {"t0": 0.0, "step": channel.h}, table,
                      values=values)
        for name, value in expected.items():
            assert np.array_equal(got[name], value), f"{key}: {name}"
    # the paper's scenarios share one topology, hence one FMU
    assert len(built) < len(channels)


# ---------------------------------------------------------------- FMI 3.0

@pytest.fixture(scope="module")
def channel_fmus3(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("channel_fmu3")
    return {key: build_channel_fmu(t, out / f"{key}.fmu", identifier=f"Channel3_{key}",
                                   fmi_version=3)
            for key, t in TOPOLOGIES.items()}


def fly_fmu_any(path, topology, config, table, *, values=None):
    """:func:`fly_fmu` through the version-neutral driver (FMI 2.0 or 3.0)."""
    from block_driver import instance

    steps = len(next(iter(table.values()))) - 1
    if values is None:
        values = start_values(topology, links=config["links"], initial=config["initial"],
                              step=config["step"], seed=config["seed"],
                              relay=config["relay"])
    names = {}
    for r, o in topology.taps:
        for st in topology.streams:
            names[f"{r}__{o}__{st.name}"] = [f"{r}__{o}__{st.name}[{e + 1}]"
                                             for e in range(st.size)]
            names[f"{r}__{o}__{st.name}_age"] = [f"{r}__{o}__{st.name}_age"]
    inputs = [f"{v}__{st.name}[{e + 1}]" for v in topology.senders for st in topology.streams
              for e in range(st.size)]
    rows = np.concatenate([table[v] for v in topology.senders], axis=1)
    with instance(path, name="ch") as fmu:
        fmu.initialize(start_time=config["t0"], values=values)
        out_refs = [fmu.refs[n] for vrs in names.values() for n in vrs]
        in_refs = [fmu.refs[n] for n in inputs]
        flat = np.empty((steps + 1, len(out_refs)))
        t0, h = config["t0"], config["step"]
        for k in range(steps + 1):
            flat[k] = fmu.get_refs(out_refs)
            if k < steps:
                fmu.set_refs(in_refs, rows[k].tolist())
                fmu.do_step(t0 + k * h, h)
        fmu.fmu.terminate()
    got, at = {}, 0
    for name, vrs in names.items():
        got[name] = flat[:, at:at + len(vrs)]
        at += len(vrs)
    return got


@pytest.mark.parametrize("key", sorted(TOPOLOGIES))
def test_fmi3_channel_fmu_gives_the_python_channel_bit_for_bit(channel_fmus3, key):
    topology = TOPOLOGIES[key]
    rng = np.random.default_rng(["triangle", "chain", "mesh"].index(key) + 3900)
    for _ in range(CONFIGS // 2):
        config = random_config(topology, rng)
        table = inputs_table(topology, rng)
        expected = fly_python(topology, config, table)
        got = fly_fmu_any(channel_fmus3[key], topology, config, table)
        for name, values in expected.items():
            assert np.array_equal(got[name].view(np.int64), values.view(np.int64)), (
                f"{key} {name} differs from the Python channel; config {config}")


def test_fmi3_channel_fmu_flies_the_shipped_compensated_scenario(plant_fmus, tmp_path):
    channel = _scenario_channels(plant_fmus)["paper-table1-compensated"]
    topology, values = from_channel(channel)
    steps = round(36.0 / channel.h)  # past the down window's start at 35 s
    table = inputs_table(topology, np.random.default_rng(39), steps)
    expected = fly_block(channel, topology, table, t0=0.0)
    path = build_channel_fmu(topology, tmp_path / "c3.fmu", start=values, fmi_version=3)
    got = fly_fmu_any(path, topology, {"t0": 0.0, "step": channel.h}, table, values={})
    for name, value in expected.items():
        assert np.array_equal(got[name].view(np.int64), value.view(np.int64)), name


def test_fmi3_value_references_and_refusals(channel_fmus3, capsys):
    import fmpy

    from block_driver import instance

    md = fmpy.read_model_description(str(channel_fmus3["triangle"]))
    refs = sorted(v.valueReference for v in md.modelVariables)
    assert refs == list(range(len(refs)))  # one space: Float64, Int32, time
    assert [v.name for v in md.modelVariables if v.causality == "independent"] == ["time"]
    assert all(not u.dependencies for u in md.outputs)  # no direct feedthrough
    with instance(channel_fmus3["triangle"]) as fmu, \
            pytest.raises(Exception, match="fmi3ExitInitializationMode"):
        fmu.initialize(values={"relay": 5})
    captured = capsys.readouterr()
    assert "relay must be 0 (newest), 1 (shortest) or 2 (none)" in captured.out + captured.err
    with instance(channel_fmus3["triangle"]) as fmu:
        fmu.initialize(values={"h": 0.02})
        with pytest.raises(Exception, match="fmi3DoStep"):
            fmu.do_step(0.0, 0.015)
        fmu.do_step(0.0, 0.02)
        with pytest.raises(Exception, match="fmi3SetInt32"):
            fmu.set({"seed": 3})


def test_fmi3_reset_starts_the_channel_afresh(channel_fmus3):
    """A lossy run, reset, the same run again: the same outputs (the generator re-seeded)."""
    from block_driver import instance

    topology = TOPOLOGIES["triangle"]
    rng = np.random.default_rng(3901)
    config = random_config(topology, rng)
    config["links"] = [replace(k, loss=0.5) for k in config["links"]]
    table = inputs_table(topology, rng, 30)
    expected = fly_python(topology, config, table)
    values = start_values(topology, links=config["links"], initial=config["initial"],
                          step=config["step"], seed=config["seed"], relay=config["relay"])
    name = next(iter(expected))
    refs_of = [f"{name}[{e + 1}]" for e in range(expected[name].shape[1])] \
        if not name.endswith("_age") else [name]
    inputs = [f"{v}__{st.name}[{e + 1}]" for v in topology.senders for st in topology.streams
              for e in range(st.size)]
    rows = np.concatenate([table[v] for v in topology.senders], axis=1)
    with instance(channel_fmus3["triangle"]) as fmu:
        for _ in range(2):
            fmu.initialize(start_time=config["t0"], values=values)
            out = [fmu.refs[n] for n in refs_of]
            got = []
            for k in range(31):
                got.append(fmu.get_refs(out))
                if k < 30:
                    fmu.set_refs([fmu.refs[n] for n in inputs], rows[k].tolist())
                    fmu.do_step(config["t0"] + k * config["step"], config["step"])
            assert np.array_equal(np.array(got), expected[name])
            fmu.fmu.terminate()
            fmu.fmu.reset()
