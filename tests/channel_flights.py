"""A channel flown by the master between smooth per-vehicle sources (channel tests' helper)."""

import numpy as np

from cosim_formation.blocks import Channel, Stream
from cosim_formation.master import Block, Diagram, Master, Port

#: base step of the flights, s
H = 0.1
#: two streams of different sizes, so that groups of streams are exercised
STREAMS = [Stream("s", 3, None), Stream("o", 2, None)]


class Source(Block):
    """Writes a different smooth signal per vehicle at every step."""

    def __init__(self, name, offset):
        super().__init__(name, outputs=[Port("s", (3,), None), Port("o", (2,), None)])
        self.offset = offset

    def output(self, t):
        self.y["s"][...] = [np.sin(t + self.offset), t * self.offset, np.cos(3 * t)]
        self.y["o"][...] = [self.offset - t, np.sin(2 * t) * self.offset]


def fly(links, vehicles, taps, relay, *, stop, snapshots=(), **options):
    """Fly to ``stop``; (result, channel, [(state, statistics) at each snapshot time]).

    ``options`` go to :class:`Channel` (``steady=...``, ``lossy=...``).
    """
    channel = Channel("ch", vehicles=vehicles, streams=STREAMS, links=links, taps=taps,
                      initial={v: {"s": np.full(3, i + 0.5), "o": np.full(2, -i)}
                               for i, v in enumerate(vehicles)},
                      step=H, seed=4, relay=relay, **options)
    d = Diagram().add(channel)
    for i, v in enumerate(vehicles):
        if f"{v}__s" in channel.inputs:
            d.add(Source(v, i + 1))
            d.connect(f"{v}.s", f"ch.{v}__s").connect(f"{v}.o", f"ch.{v}__o")
    master = Master(d, step=H)
    snaps = []
    for t in snapshots:
        master.run(t)
        snaps.append((channel.get_state(), channel.statistics()))
    return master.run(stop), channel, snaps
