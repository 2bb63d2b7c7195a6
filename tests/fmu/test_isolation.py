"""FMUs in a host process of their own: the same numbers, states and logs; a crash, an exit
or a hang of the FMU fails the run, with the rows up to it, instead of ending this process.

The FMUs are the hand-written C test models (tests/fmu/models): Types2/Types3 for every
FMI type, Faulty2/Faulty3 for the faults (a null dereference, abort(), an endless loop,
exit(3) in the doStep from ``fault_at`` on), Ball2 for Model Exchange. The reference of
every isolated run is the same FMU run in this process.
"""

import time

import numpy as np
import psutil
import pytest

from cosim_formation import cli
from cosim_formation.errors import BlockFailedError, FMUError
from cosim_formation.fmu import FMUBlock
from cosim_formation.fmu.log import FMULog
from cosim_formation.master import Block, Diagram, Master, Port, Recorder
from cosim_formation.policy import ExecutionPolicy

FAULTS = {1: "killed by signal 11 (SIGSEGV", 2: "killed by signal 6 (SIGABRT",
          4: "ended its host process in {call} at t = 5 s: exit status 3"}


class Everything(FMULog):
    """A log that keeps every message."""

    def __init__(self):
        super().__init__(level="off")
        self.all = []

    def message(self, instance, status, category, text):
        super().message(instance, status, category, text)
        self.all.append((instance, status, category, text))


class Ramp(Block):
    def __init__(self, name, dtype="float64"):
        super().__init__(name, outputs=[Port("y", (), None, dtype)])

    def output(self, t):
        self.y["y"][...] = 1.5 * t + 0.25


def _fly(fmu, *, isolation, engine="compiled", step=0.1, stop=1.0, **block):
    d = Diagram().add(Ramp("src"), FMUBlock("f", fmu, isolation=isolation, **block))
    d.connect("src.y", "f.u")
    master = Master(d, step=step, policy=ExecutionPolicy(engine=engine))
    return master.run(stop), master


@pytest.mark.parametrize("name", ["Types2", "Types3"])
@pytest.mark.parametrize("engine", ["compiled", "plain"])
def test_an_isolated_fmu_gives_the_same_bits_for_every_type(c_fmus, name, engine):
    out = {}
    for isolation in ("none", "process"):
        out[isolation] = _fly(c_fmus[name], isolation=isolation, engine=engine,
                              inputs=["u"], start={"stop_at": 0.75})
    (mine, master), (theirs, _) = out["process"], out["none"]
    assert master.provenance.blocks["f"]["isolation"] == "process"
    assert mine.values.tobytes() == theirs.values.tobytes() and len(mine) > 5
    assert mine.typed.keys() == theirs.typed.keys() and mine.typed
    for port, values in mine.typed.items():  # strings, binaries, integers, booleans
        assert values.tolist() == theirs.typed[port].tolist(), port
    assert mine.ended == theirs.ended and mine.end_time == theirs.end_time


@pytest.mark.parametrize("name", ["Faulty2", "Faulty3"])
def test_the_compiled_loop_drives_an_isolated_fmu_through_its_functions(c_fmus, name):
    fast, master = _fly(c_fmus[name], isolation="process", outputs=["x", "level"], stop=3.0)
    assert master.compiled
    assert master.provenance.blocks["f"]["form"].startswith("FMI ")
    plain, _ = _fly(c_fmus[name], isolation="none", engine="plain", outputs=["x", "level"],
                    stop=3.0)
    assert fast.values.tobytes() == plain.values.tobytes()
    # x' = u with u = 1.5 t + 0.25 held over each step: x(t_k) = sum of h u(t_j), j < k
    t = np.arange(31) * 0.1
    np.testing.assert_allclose(fast["f.x"], np.concatenate([[0], np.cumsum(
        0.1 * (1.5 * t[:-1] + 0.25))]), rtol=1e-12)


@pytest.mark.parametrize("name", ["Faulty2", "Faulty3"])
def test_states_and_log_messages_cross_unchanged(c_fmus, name):
    states, logs = {}, {}
    for isolation in ("none", "process"):
        log = Everything()
        block = FMUBlock("f", c_fmus[name], outputs=["x", "level"], isolation=isolation,
                         log=log)
        d = Diagram().add(Ramp("src"), block).connect("src.y", "f.u")
        master = Master(d, step=0.1, policy=ExecutionPolicy(engine="plain"))
        master.run(2.0)
        block.initialize(0.0)
        for k in range(7):
            block.update(0.1 * k, 0.1)
        saved = block.get_state()
        block.update(0.7, 0.1)
        block.set_state(saved)  # back to t = 0.7 s
        block.output(0.7)
        states[isolation] = (saved, block.y["x"].copy(), block.y["level"].copy())
        block.close()
        logs[isolation] = log.all
    assert states["process"][0] == states["none"][0] and len(states["none"][0]) > 8
    assert [a.tobytes() for a in states["process"][1:]] == \
        [a.tobytes() for a in states["none"][1:]]
    # printf formats with their arguments, statuses, categories: as in this process
    assert logs["process"] == logs["none"]
    assert ("f", 0, "info", "10 steps done") in logs["none"]


@pytest.mark.parametrize("name", ["Faulty2", "Faulty3"])
def test_debug_logging_crosses_with_its_categories(c_fmus, name):
    logs = {}
    for isolation in ("none", "process"):
        log = Everything()
        block = FMUBlock("f", c_fmus[name], outputs=["x"], isolation=isolation, log=log)
        d = Diagram().add(Ramp("src"), block).connect("src.y", "f.u")
        Master(d, step=0.1, policy=ExecutionPolicy(engine="plain")).run(0.2)
        block.initialize(0.0)
        block._slave._live().setDebugLogging(True, ["events", "logStatusError"])
        block._slave._live().setDebugLogging(False, [])
        block.close()
        logs[isolation] = [entry for entry in log.all if "debug logging" in entry[3]]
    assert logs["process"] == logs["none"] == [
        ("f", 0, "info", "debug logging on, 2 categories, the last logStatusError"),
        ("f", 0, "info", "debug logging off, 0 categories, the last -")]


@pytest.mark.parametrize("name", ["Ball2", "Ball3"])
def test_a_model_exchange_fmu_isolated_with_its_calls_gives_the_same_bits(c_fmus, name):
    runs = {}
    for isolation in ("none", "process"):
        block = FMUBlock("ball", c_fmus[name], inputs=[], isolation=isolation)
        master = Master(Diagram().add(block), step=0.05)
        runs[isolation] = master.run(1.0), master.provenance.blocks["ball"]
    assert runs["process"][1]["isolation"] == "process"
    assert runs["process"][0].values.tobytes() == runs["none"][0].values.tobytes()


def _pair(fmu, *, fault, log, timeout=None):
    """A failing FMU and a sound one that logs "terminated" when terminated."""
    bad = FMUBlock("bad", fmu, outputs=["x", "level"], isolation="process", log=log,
                   start={"fault": fault, "fault_at": 5.0}, call_timeout=timeout)
    good = FMUBlock("good", fmu, outputs=["level"], isolation="process", log=log)
    d = Diagram().add(Ramp("src"), Ramp("src2"), bad, good)
    return d.connect("src.y", "bad.u").connect("src2.y", "good.u"), bad, good


@pytest.mark.parametrize("name", ["Faulty2", "Faulty3"])
@pytest.mark.parametrize("fault", [1, 2, 4])
def test_a_crash_fails_the_run_with_one_message_and_the_rows_up_to_it(c_fmus, name, fault):
    call = "fmi2DoStep" if name == "Faulty2" else "fmi3DoStep"
    log = FMULog(level="off")
    d, bad, good = _pair(c_fmus[name], fault=fault, log=log)
    master = Master(d, step=0.2, recorder=Recorder(["bad.x", "good.level"]))
    pids = []
    bad_start, good_start = bad.initialize, good.initialize

    def spy(block, start):
        def initialize(t0):
            start(t0)
            pids.append(block.host_pid())
        return initialize

    bad.initialize, good.initialize = spy(bad, bad_start), spy(good, good_start)
    with pytest.raises(BlockFailedError) as caught:
        master.run(10.0)
    err = caught.value
    assert (err.block, err.phase, err.time, err.step) == ("bad", "update", 5.0, 25)
    message = str(err)
    assert f"the FMU {name}.fmu " in message and f" in {call} at t = 5 s" in message
    assert FAULTS[fault].format(call=call) in message
    assert f"fault {fault} at t = 5" in message  # the FMU's last message, before it died
    # the rows up to the last completed step, marked incomplete
    assert not err.result.complete and err.result.time[-1] == pytest.approx(5.0)
    assert len(err.result) == 26
    # the sound FMU was terminated and freed, and no host process is left behind
    assert any("[good] ok: terminated" in m for m in log.recent)
    assert len(pids) == 2 and all(pids)
    assert not any(psutil.pid_exists(p) and psutil.Process(p).status() != "zombie"
                   for p in pids)


@pytest.mark.parametrize("name", ["Faulty2", "Faulty3"])
def test_a_hang_is_ended_by_the_time_limit(c_fmus, name):
    log = FMULog(level="off")
    d, _, _ = _pair(c_fmus[name], fault=3, log=log, timeout=0.3)
    master = Master(d, step=0.2)
    start = time.monotonic()
    with pytest.raises(BlockFailedError) as caught:
        master.run(10.0)
    assert time.monotonic() - start < 30  # not the default 60 s: the block's limit
    message = str(caught.value)
    call = "fmi2DoStep" if name == "Faulty2" else "fmi3DoStep"
    assert f"did not return from {call} within 0.3 s (call_timeout) at t = 5 s: its host " \
           "process was killed" in message
    assert len(caught.value.result) == 26
    assert any("[good] ok: terminated" in m for m in log.recent)
    assert master.provenance.blocks["bad"]["call_timeout"] == 0.3


def test_where_an_fmu_runs_by_default_and_why(c_fmus, plant_fmus):
    foreign = FMUBlock("f", c_fmus["Faulty2"], outputs=["x"])
    ours = FMUBlock("p", plant_fmus["LinearHover"], inputs=[], outputs=["x"])
    master = Master(Diagram().add(Ramp("src"), foreign, ours).connect("src.y", "f.u"),
                    step=0.1)
    master.run(0.5)
    blocks = master.provenance.blocks
    assert blocks["f"]["isolation"] == "process" and blocks["f"]["call_timeout"] == 60.0
    assert "not built by cosim-formation (hand-written test model)" in \
        blocks["f"]["isolation_reason"]
    assert blocks["p"]["isolation"] == "none" and "call_timeout" not in blocks["p"]
    assert blocks["p"]["isolation_reason"].startswith("built by cosim-formation")
    for rule, expected in (("all", "process"), ("none", "none")):
        master = Master(Diagram().add(Ramp("src"), FMUBlock("f", c_fmus["Faulty2"])).connect(
            "src.y", "f.u"), step=0.1, policy=ExecutionPolicy(isolation=rule))
        master.run(0.2)
        assert master.provenance.blocks["f"]["isolation"] == expected


def test_a_time_limit_is_refused_where_it_cannot_be_enforced(c_fmus, plant_fmus):
    with pytest.raises(FMUError, match=r"call_timeout 2 s cannot be enforced for an FMU "
                                       r"that runs in this process \(isolation = none\)"):
        FMUBlock("f", c_fmus["Faulty2"], isolation="none", call_timeout=2.0)
    with pytest.raises(FMUError, match="isolation 'elsewhere' is not one of"):
        FMUBlock("f", c_fmus["Faulty2"], isolation="elsewhere")
    with pytest.raises(FMUError, match="call_timeout -1 must be above 0"):
        FMUBlock("f", c_fmus["Faulty2"], call_timeout=-1)
    ours = FMUBlock("p", plant_fmus["LinearHover"], inputs=[], call_timeout=2.0)
    with pytest.raises(BlockFailedError, match=r"cannot be enforced: the FMU runs in this "
                                               r"process \(built by cosim-formation"):
        Master(Diagram().add(ours), step=0.1).run(0.2)
    assert ExecutionPolicy.from_env({"COSIM_FORMATION_ISOLATION": "ALL"}).isolation == "all"


def test_fmu_simulate_writes_the_rows_up_to_a_crash_and_exits_1(c_fmus, tmp_path, capsys):
    out = tmp_path / "out.csv"
    code = cli.main(["fmu", "simulate", str(c_fmus["Faulty2"]), "--stop-time", "10",
                     "--step", "0.1", "--start", "fault=1", "--start", "fault_at=5",
                     "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    assert "Faulty2.fmu: the run failed at t = 5 s: block 'Faulty2': the FMU Faulty2.fmu " \
           "crashed in fmi2DoStep at t = 5 s: its host process was killed by signal 11 " \
           "(SIGSEGV" in err
    assert f"the rows computed (51, up to t = 5 s) are in {out}" in err
    lines = out.read_text().splitlines()
    assert lines[0] == "time,x,level,counter" and len(lines) == 52
    assert lines[-1].startswith("5,")
    assert cli.main(["fmu", "simulate", str(c_fmus["Faulty2"]), "--stop-time", "1",
                     "--isolation", "none", "--call-timeout", "1"]) == 2
    assert "cannot be enforced" in capsys.readouterr().err


def test_a_foreign_plant_is_linearised_through_its_host_to_the_same_bits(c_fmus, monkeypatch):
    import tomllib
    from pathlib import Path

    from cosim_formation.fmu import linearize, slave
    from cosim_formation.fmu.plant_map import PlantMap

    table = tomllib.loads((Path(__file__).parent / "models" / "aero2-map.toml").read_text())
    mapping = PlantMap.from_table(table, where="aero2-map.toml")
    proxies = []
    real = slave.proxy_folder
    monkeypatch.setattr(slave, "proxy_folder",
                        lambda *a, **k: proxies.append(a[0]) or real(*a, **k))
    models = {}
    for rule in ("foreign", "none"):  # Aero2 is hand-written: isolated, then in process
        monkeypatch.setenv("COSIM_FORMATION_ISOLATION", rule)
        models[rule] = linearize.linearize_plant(c_fmus["Aero2"], mapping=mapping)
    assert len(proxies) == 1  # the first one through its proxy, the second one not
    for name in ("A", "B", "C", "D"):
        mine, theirs = getattr(models["foreign"], name), getattr(models["none"], name)
        assert mine.tobytes() == theirs.tobytes(), name
    assert np.abs(models["foreign"].B).max() > 0
