"""The channel's steady fast path beside its exact stepper, on the links of Table 1.

Usage: python bench/bench_channel.py [--followers N] [--stop S] [--repeat R]

A formation of a leader and N followers (Table 1's delays: 0.2 s on the states, 0.1 s on
the outputs; relays between the followers), the channel alone fed by smooth sources,
flown for S seconds at 10 ms with the fast path on and off. Prints the median wall time
per step (us) of each over R repetitions and their ratio; the two runs give the same
numbers (checked). Machines are noisy: compare the figures of one run with each other.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from cosim_formation.blocks import Channel, Link, Stream
from cosim_formation.master import Block, Diagram, Master, Port, Recorder

H = 0.01
STREAMS = [Stream("states", 12, None), Stream("outputs", 3, None)]


class Source(Block):
    """Smooth states and outputs of one vehicle."""

    def __init__(self, name: str, offset: float) -> None:
        super().__init__(name, outputs=[Port("states", (12,), None),
                                        Port("outputs", (3,), None)])
        self.offset = offset

    def output(self, t: float) -> None:
        self.y["states"][...] = np.sin(t + self.offset + np.arange(12))
        self.y["outputs"][...] = np.cos(t * self.offset + np.arange(3))


def fly(followers: int, stop: float, *, steady: bool) -> tuple[float, np.ndarray]:
    vehicles = ["leader", *[f"follower{i + 1}" for i in range(followers)]]
    links = [Link("leader", f, delays={"states": 0.2, "outputs": 0.1}) for f in vehicles[1:]]
    links += [Link(a, b, delays={"states": 0.2, "outputs": 0.1})
              for a in vehicles[1:] for b in vehicles[1:] if a != b]
    channel = Channel("channel", vehicles=vehicles, streams=STREAMS, links=links,
                      taps=[(f, "leader") for f in vehicles[1:]], initial={}, step=H,
                      steady=steady)
    diagram = Diagram().add(channel)
    for i, v in enumerate(vehicles):
        diagram.add(Source(v, 0.3 * i + 0.1))
        diagram.connect(f"{v}.states", f"channel.{v}__states")
        diagram.connect(f"{v}.outputs", f"channel.{v}__outputs")
    ports = [f"channel.{f}__leader__states" for f in vehicles[1:]]
    master = Master(diagram, step=H, recorder=Recorder(ports))
    start = time.perf_counter()
    result = master.run(stop)
    return time.perf_counter() - start, np.column_stack([result[p] for p in ports])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--followers", type=int, default=2)
    parser.add_argument("--stop", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    steps = round(args.stop / H)
    times: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(args.repeat):
        for steady in (True, False):
            wall, values = fly(args.followers, args.stop, steady=steady)
            times[steady].append(wall / steps * 1e6)
            if steady:
                fast_values = values
            elif not np.array_equal(values, fast_values):
                raise SystemExit("the fast path gave other numbers than the exact stepper")
    fast, exact = (statistics.median(times[s]) for s in (True, False))
    print(f"channel, leader + {args.followers} followers, {steps} steps of {H} s")
    print(f"{'exact stepper':<22} {exact:8.2f} us/step")
    print(f"{'steady fast path':<22} {fast:8.2f} us/step")
    print(f"{'ratio exact / fast':<22} {exact / fast:8.2f}")


if __name__ == "__main__":
    main()
