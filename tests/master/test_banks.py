"""Banks (array evaluation of many blocks of one kind) write what the blocks would write."""

from __future__ import annotations

import numpy as np
import pytest

from cosim_formation.blocks import InputDisturbance, MotorMixer, Step
from cosim_formation.blocks.mixer import mix
from cosim_formation.blocks.timefunctions import TimeFunction
from cosim_formation.master import Block, Diagram, Master, Port, Recorder, banks
from cosim_formation.scenario.builder import build
from cosim_formation.scenario.formations import formation_scenario
from cosim_formation.scenario.loader import scenario_from_data


class Noise(Block):
    """Random vectors of a given size, new at every step (seeded)."""

    def __init__(self, name: str, size: int | None, unit, seed: int):
        super().__init__(name, outputs=[Port("y", () if size is None else (size,), unit)])
        self.rng = np.random.default_rng(seed)
        self.size = size

    def output(self, t):
        self.y["y"][...] = self.rng.normal(size=self.size) * 10.0 ** self.rng.integers(-3, 4)



def mixer_diagram(n: int) -> Diagram:
    d = Diagram()
    units = ("N", "rad/s2", "rad/s2", "rad/s2")
    for i in range(n):
        d.add(Noise(f"n{i}", 4, units, seed=i))
    for i in range(n):
        d.add(InputDisturbance(f"v{i}__in", channels=[
            TimeFunction((Step(0.1 * (i + 1), 0.05 * i),)) if (i + c) % 3 == 0 else
            TimeFunction() for c in range(4)]))
    for i in range(n):
        d.add(MotorMixer(f"v{i}__mixer", mass=0.5 + 0.1 * i, g=9.81))
    for i in range(n):
        d.connect(f"n{i}.y", f"v{i}__in.u_in").connect(f"v{i}__in.u_out", f"v{i}__mixer.U")
    return d


def fly(make, monkeypatch, mode: str, stop: float = 1.0):
    monkeypatch.setenv(banks.ENV, mode)
    master = Master(make(), step=0.01)
    return master.run(stop), master


def test_mixer_and_input_disturbance_banks_equal_the_blocks(monkeypatch) -> None:
    fast, master = fly(lambda: mixer_diagram(9), monkeypatch, "on")
    plain, reference = fly(lambda: mixer_diagram(9), monkeypatch, "off")
    kinds = [o.name for o in master._out_owner[0] if isinstance(o, banks.Bank)]
    assert kinds == ["v0__in", "v0__mixer"]
    assert not any(isinstance(o, banks.Bank) for o in reference._out_owner[0])
    assert fast.values.tobytes() == plain.values.tobytes()
    for i in range(9):  # and both are eq. (22)
        np.testing.assert_allclose(plain[f"v{i}__mixer.pwm"],
                                   mix(plain[f"v{i}__in.u_out"], mass=0.5 + 0.1 * i, g=9.81),
                                   rtol=1e-14, atol=1e-12)


def test_few_blocks_keep_their_own_calls(monkeypatch) -> None:
    _, master = fly(lambda: mixer_diagram(banks.MIN_BANK - 1), monkeypatch, "on")
    assert not any(isinstance(o, banks.Bank) for o in master._out_owner[0])


class Pass(Block):
    """y = u + offset, feedthrough; bankable (a bank that records it was used)."""

    used = 0

    def __init__(self, name: str, offset: float):
        super().__init__(name, inputs=[Port("u", (), "m")], outputs=[Port("y", (), "m")],
                         feedthrough=["u"])
        self.offset = offset
        self.bank_key = "Pass"

    def output(self, t):
        self.y["y"][...] = self.u["u"] + self.offset

    @classmethod
    def make_bank(cls, members):
        def output(t):
            Pass.used += 1
            for m in members:
                m.output(t)
        return output


def test_no_bank_where_a_member_feeds_a_reader_of_another(monkeypatch) -> None:
    # p0 -> r -> p1 .. p6: r reads p0 and feeds p1, so no single place fits them all
    def make():
        d = Diagram().add(Noise("src", None, "m", seed=1))
        d.add(*[Pass(f"p{i}", float(i)) for i in range(7)], Relay())
        d.connect("src.y", "p0.u")
        d.connect("p0.y", "r.u")
        for i in range(1, 7):
            d.connect("r.y", f"p{i}.u")
        return d

    Pass.used = 0
    fast, master = fly(make, monkeypatch, "on")
    plain, _ = fly(make, monkeypatch, "off")
    assert Pass.used == 0 and not any(isinstance(o, banks.Bank) for o in master._out_owner[0])
    assert fast.values.tobytes() == plain.values.tobytes()


def test_a_bank_goes_after_its_sources_and_before_its_readers(monkeypatch) -> None:
    def make():
        d = Diagram().add(*[Pass(f"p{i}", float(i)) for i in range(7)], Relay())
        d.add(Noise("src", None, "m", seed=2))
        for i in range(7):
            d.connect("src.y", f"p{i}.u")
        d.connect("p3.y", "r.u")
        return d

    Pass.used = 0
    fast, master = fly(make, monkeypatch, "on")
    plain, _ = fly(make, monkeypatch, "off")
    names = [o.name for o in master._out_owner[0]]
    assert names.index("src") < names.index("p0") < names.index("r")
    assert Pass.used > 0
    assert fast.values.tobytes() == plain.values.tobytes()


class Relay(Block):
    def __init__(self):
        super().__init__("r", inputs=[Port("u", (), "m")], outputs=[Port("y", (), "m")],
                         feedthrough=["u"])

    def output(self, t):
        self.y["y"][...] = 2.0 * self.u["u"]


@pytest.mark.parametrize("followers", [8])
def test_a_disturbed_formation_flies_the_same_with_banks(plant_fmus, monkeypatch, followers):
    data = formation_scenario(shape="v", followers=followers, stop_time=3.0,
                              plant=str(plant_fmus["LinearHover"]))
    names = [v["name"] for v in data["vehicles"]]
    data["disturbances"] = {
        "input": [{"vehicle": names[1], "value": [0.01, 0.02, 0.0, 0.03], "start": 0.5},
                  {"vehicle": names[4], "value": [0.02] * 4, "start": [1.0, 1.5, 2.0, 2.5]}],
        "output": [{"vehicle": names[2], "value": [0.05, 0.0, 0.1], "start": 1.0},
                   {"vehicle": names[5], "value": [0.1, 0.05, 0.15], "start": [0.5, 1.0, 2.0]}]}
    loaded = scenario_from_data(data, path=plant_fmus["LinearHover"].parent / "v.toml",
                                source="v", fmu_dirs=[plant_fmus["LinearHover"].parent])
    results = {}
    monkeypatch.setenv("COSIM_FORMATION_LOOP", "off")  # the banks, not the compiled loop
    for mode in ("on", "off"):
        monkeypatch.setenv(banks.ENV, mode)
        flight = build(loaded)
        master = Master(flight.diagram, step=0.01, recorder=Recorder(flight.recorded_ports),
                        check_finite=True)
        results[mode] = master.run(3.0)
        bank_names = {o.name for o in master._out_owner[0] if isinstance(o, banks.Bank)}
        assert len(bank_names) == (3 if mode == "on" else 0)
    assert results["on"].values.tobytes() == results["off"].values.tobytes()
