"""The finite check of a buffer too large for one dot product finds the same signals."""

from __future__ import annotations

import numpy as np
import pytest

from cosim_formation.master import Block, BlockFailedError, Diagram, Master, Port
from cosim_formation.master.observers import FINITE_DOT_MAX


class Wide(Block):
    """A vector of ``size`` ones; element ``at`` becomes ``bad`` from ``t_bad`` on."""

    def __init__(self, name: str, size: int, at: int, bad: float, t_bad: float):
        super().__init__(name, outputs=[Port("y", (size,), None)])
        self.at, self.bad, self.t_bad = at, bad, t_bad

    def output(self, t):
        y = self.y["y"]
        y[...] = 1e200  # squares overflow: the element-wise test decides either way
        if t >= self.t_bad - 1e-12:
            y[self.at] = self.bad


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("size", [16, FINITE_DOT_MAX + 1000])
@pytest.mark.parametrize("bad", [np.nan, np.inf, 1.0])
def test_large_and_small_buffers_are_checked_alike(size, bad) -> None:
    d = Diagram().add(Wide("a", 8, 0, 1.0, 0.0), Wide("w", size, size // 2, bad, 0.3))
    master = Master(d, step=0.1, check_finite=True)
    if bad == 1.0:
        assert master.run(1.0).complete
        return
    with pytest.raises(BlockFailedError, match=r"signal w\.y\[(\d+)\] is not finite") as exc:
        master.run(1.0)
    assert exc.value.step == 3
    assert f"w.y[{size // 2}]" in str(exc.value)
