"""The followers' controllers as one bank equal the per-follower controller (eq. 21)."""

import numpy as np
import pytest

from cosim_formation.blocks import FollowerController, FollowerControllers
from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.master import Block, Diagram, Master, Port, Recorder
from cosim_formation.master.block import Gather

H = 0.01


class Noise(Block):
    """Writes a seeded random vector at every step (a stand-in for the diagram's signals)."""

    def __init__(self, name, n, seed):
        super().__init__(name, outputs=[Port("y", (n,), None)])
        self.rng = np.random.default_rng(seed)
        self.n = n

    def output(self, t):
        self.y["y"][...] = self.rng.normal(size=self.n)


@pytest.fixture(scope="module")
def designs():
    leader = design_leader(linear_model(mass=2.0))
    return {m: design_follower(linear_model(mass=m), leader) for m in (0.64, 0.9)}


@pytest.mark.parametrize("masses", [(0.64, 0.64, 0.64), (0.64, 0.9, 0.64)])
def test_bank_equals_the_per_follower_controllers(designs, masses):
    names = [f"f{i}" for i in range(len(masses))]
    bank = FollowerControllers("bank", designs={n: designs[m] for n, m in zip(
        names, masses, strict=True)})
    assert bank.shared == (len(set(masses)) == 1)
    d = Diagram().add(bank)
    for i, (n, m) in enumerate(zip(names, masses, strict=True)):
        single = FollowerController(f"{n}__ctrl", design=designs[m])
        d.add(single)
        for port, size in (("x", 12), ("xl", 12), ("yl", 3), ("d", 3)):
            d.add(Noise(f"{n}_{port}", size, seed=10 * i + size + len(port)))
            d.connect(f"{n}_{port}.y", f"{n}__ctrl.{port}")
            d.connect(f"{n}_{port}.y", f"bank.{n}__{port}")
    signals = [f"{n}__ctrl.{p}" for n in names for p in ("U", "e_y")]
    signals += [f"bank.{n}__{p}" for n in names for p in ("U", "e_y")]
    result = Master(d, step=H, recorder=Recorder(signals)).run(1.0)
    for n in names:
        for p in ("U", "e_y"):
            single, banked = result[f"{n}__ctrl.{p}"], result[f"bank.{n}__{p}"]
            assert np.abs(single).max() > 0.1  # the signals are not trivially zero
            np.testing.assert_allclose(banked, single, rtol=1e-12, atol=1e-12)


def test_gather_copies_scattered_views_and_reads_stacked_ones_in_place():
    buffer = np.arange(20.0)
    stacked = [buffer[i:i + 3] for i in (0, 5, 10)]
    gather = Gather(stacked)
    assert gather.copies == [] and np.shares_memory(gather.array, buffer)
    scattered = [buffer[i:i + 3] for i in (0, 5, 12, 3)]
    gather = Gather(scattered)
    buffer[:] = -buffer
    np.testing.assert_array_equal(gather(), np.stack(scattered))
