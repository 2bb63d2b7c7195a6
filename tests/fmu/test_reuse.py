"""An FMU instance reset and reused for a new run gives the numbers of a fresh instance."""

import numpy as np
import pytest

from cosim_formation.fmu import FMUBlock, reuse
from cosim_formation.master import Block, Diagram, Port, simulate

H = 0.1


class Const(Block):
    """One constant output per input port of the FMU (its shape and dtype)."""

    def __init__(self, name, ports, value):
        super().__init__(name, outputs=[Port(p.name, p.shape, None, p.dtype)
                                        for p in ports])
        self.value = value

    def output(self, t):
        for port in self.outputs.values():
            self.y[port.name][...] = self.value if port.dtype != "bool" else self.value > 0


def fly(path, *, start, value, stop=1.0):
    """Every input held at ``value``; the recorded outputs of every type, by name."""
    block = FMUBlock("f", path, start=start)
    ports = list(block.inputs.values())
    d = Diagram().add(block)
    if ports:
        d.add(Const("c", ports, value))
        for p in ports:
            d.connect(f"c.{p.name}", f"f.{p.name}")
    try:
        res = simulate(d, step=H, stop_time=stop)
    finally:
        block.close()
    return {name: res[f"f.{name}"] for name in block.outputs}


def assert_same(a, b):
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


CASES = {  # FMU: (start values of the first run, of the second run)
    "LinearHover": ({"m": 1.3, "x0": 0.4, "c_drag": 0.2}, {"z0": -0.1}),
    "Nonlinear": ({"m": 1.3, "x0": 0.4}, {"z0": -0.1}),
    "LinearHover3": ({"m": 1.3, "x0": 0.4, "c_drag": 0.2}, {"z0": -0.1}),
    "Ball2": ({"h0": 2.0, "e": 0.5, "t_kick": 0.3, "dv": 1.0}, {}),
    "Ball3": ({"h": 2.0, "e": 0.5, "max_bounces": 2}, {}),
    "Types2": ({}, {}),
    "Types3": ({}, {}),
    "Aero2": ({}, {}),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_reset_instance_gives_the_numbers_of_a_fresh_one(name, c_fmus, plant_fmus,
                                                            fmi3_plant_fmus, monkeypatch):
    fmus = {**c_fmus, **plant_fmus, **{f"{k}3": v for k, v in fmi3_plant_fmus.items()}}
    path = fmus[name]
    first, second = CASES[name]
    taken = []
    take = reuse.take
    monkeypatch.setattr(reuse, "take", lambda key: taken.append(take(key)) or taken[-1])
    with reuse.reused_instances():
        fly(path, start=first, value=1.5)
        assert reuse.parked() == 1
        again = fly(path, start=second, value=-0.5)
        assert reuse.parked() == 1
    assert reuse.parked() == 0 and taken[-1] is not None
    fresh = fly(path, start=second, value=-0.5)
    assert_same(again, fresh)
    # the first run differs (the test can fail)
    assert any(not np.array_equal(fly(path, start=first, value=1.5)[n], fresh[n])
               for n in fresh)


def test_outside_the_scope_instances_are_freed(c_fmus):
    fly(c_fmus["Ball2"], start={}, value=0.0)
    assert reuse.parked() == 0


def test_an_fmu_instantiated_only_once_per_process_is_never_parked(c_fmus, tmp_path):
    import zipfile

    fmu = tmp_path / "Once2.fmu"
    with zipfile.ZipFile(c_fmus["Types2"]) as src, zipfile.ZipFile(fmu, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b"<CoSimulation ",
                                    b'<CoSimulation canBeInstantiatedOnlyOncePerProcess="true" ')
            dst.writestr(item, data)
    with reuse.reused_instances():
        fly(fmu, start={}, value=0.0)
        assert reuse.parked() == 0


def test_an_fmu_that_cannot_reset_is_instantiated_again(c_fmus, monkeypatch):
    from cosim_formation.errors import FMUError
    from cosim_formation.fmu import slave

    def refuse(self, t):
        raise FMUError("no reset")

    with reuse.reused_instances():
        fly(c_fmus["Ball2"], start={"h0": 3.0}, value=0.0)
        monkeypatch.setattr(slave.Slave, "reset", refuse)
        again = fly(c_fmus["Ball2"], start={}, value=0.0)
    assert_same(again, fly(c_fmus["Ball2"], start={}, value=0.0))
