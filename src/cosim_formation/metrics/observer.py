"""The flight metrics, from every step: formation errors, closest approach, relay takeover.

:class:`FlightMetrics` watches a run (an :class:`~cosim_formation.master.observers.
Observer`) and keeps, from the signal buffer at every step t_k whatever is recorded:

- per follower, the formation error ``e = p_F - p_L - d`` (measured positions, the
  separation in force, m): the sum of ``|e|^2`` and the largest ``|e|`` from the settle
  time on, and the last ``e``; the sum and the largest of the ages of the leader's data it
  holds (every step);
- the closest approach: the smallest distance between the true positions (the plants') of
  two vehicles, the pair and the time (ties: the earliest step, then the first pair in the
  vehicles' order); the time of the last step seen;
- per down window of a link from the leader to a follower, the first step in it at which
  the follower's output age grows by less than the step: the relay takes over.

Its :meth:`FlightMetrics.step` is the plain loop's reference; the compiled loop advances
its C core (``metrics_core.c``, :meth:`FlightMetrics.kernel`) at the same point of every
step instead, with the same arithmetic in the same order, and the core's accumulators
become the observer's when the run ends. :meth:`FlightMetrics.result` turns either into the
summary's numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.loop.kernels import CoreHandle, CoreKernel
from cosim_formation.master.observers import Master, Observer
from cosim_formation.native.core import CoreSpec, Variable

#: the core's C file, beside this module
CORE = Path(__file__).with_name("metrics_core.c")
#: accumulators per follower: count, sum of |e|^2, max |e|, last e (3), age sums (2),
#: age maxima (2), samples (metrics_core.c's F_* offsets)
F_STRIDE = 11
F_COUNT, F_SUM2, F_MAX, F_FINAL, F_AGE_SUM, F_AGE_MAX, F_SAMPLES = 0, 1, 2, 3, 6, 8, 10
#: tolerance of the comparison of a step's time with the settle time and windows, s
TIME_EPS = 1e-9

#: where a signal is: (``block.port``, element or None)
Port = tuple[str, int | None]


@dataclass(frozen=True)
class Window:
    """A down window of the link from the leader to ``follower``, [start, end) in s."""

    follower: str
    start: float
    end: float


def _round(value: float) -> float | None:
    return float(f"{value:.10g}") if math.isfinite(value) else None


class FlightMetrics(Observer):
    """The metrics of a formation flight from every step (see the module docstring).

    Parameters
    ----------
    leader : str
        The leader's name.
    followers : sequence of str
        The followers, in order.
    vehicles : sequence of str
        Every vehicle, in the order of the closest approach's pairs and ties.
    ports : mapping of str to (str, int or None)
        ``"vehicle.signal"`` -> where it is (a flight's ``signals``): ``v.x/y/z`` and
        ``v.plant_x/y/z`` of every vehicle; ``f.d_x/y/z``, ``f.age_states``,
        ``f.age_outputs`` of every follower.
    settle_time : float
        The formation-error statistics start here, s.
    step : float
        The base step h, s.
    windows : sequence of Window
        The down windows of the links from the leader to a follower.

    """

    period = 1

    def __init__(self, *, leader: str, followers: Sequence[str], vehicles: Sequence[str],
                 ports: Mapping[str, Port], settle_time: float, step: float,
                 windows: Sequence[Window] = ()) -> None:
        self.leader, self.followers = leader, tuple(followers)
        self.vehicles = tuple(vehicles)
        if sorted(self.vehicles) != sorted((leader, *self.followers)):
            raise ValueError(f"vehicles {list(vehicles)} are not the leader {leader!r} and "
                             f"the followers {list(followers)}")
        self.ports = dict(ports)
        self.settle_time, self.h = float(settle_time), float(step)
        self.windows = tuple(windows)
        n_f, n_w = len(self.followers), len(self.windows)
        self.accumulators = np.zeros(F_STRIDE * n_f + 5 + n_w)

    # --- where the inputs are --------------------------------------------------------
    def _indices(self, master: Master) -> np.ndarray:
        """Buffer indices of the inputs, in the core's order.

        Measured and true positions (3 + 3 per vehicle), separations (3 per follower),
        ages (2 per follower).
        """
        def at(name: str) -> int:
            port, element = self.ports[name]
            offset, _ = master.slots[port]
            return offset + (element or 0)

        names = [f"{v}.{a}" for v in (self.leader, *self.followers) for a in "xyz"]
        names += [f"{v}.plant_{a}" for v in self.vehicles for a in "xyz"]
        names += [f"{f}.d_{a}" for f in self.followers for a in "xyz"]
        names += [f"{f}.age_{s}" for f in self.followers for s in ("states", "outputs")]
        return np.array([at(n) for n in names], dtype=np.intp)

    def start(self, master: Master, t0: float, steps: int) -> None:
        """Find the inputs in the buffer; empty the accumulators."""
        self._buffer = master.buffer
        self._index = self._indices(master)
        self._pairs = np.triu_indices(len(self.vehicles), 1)  # first < second, in order
        n_f = len(self.followers)
        acc = self.accumulators
        acc[...] = 0.0
        acc[F_STRIDE * n_f] = math.inf
        acc[F_STRIDE * n_f + 1:] = math.nan  # closest pair and time, time reached, relays
        self._last_age = [math.nan] * n_f

    # --- the plain loop's reference -----------------------------------------------------
    def step(self, k: int, t: float) -> None:
        """Take the signals at t_k (the arithmetic of ``metrics_core.c``, in its order)."""
        values = self._buffer[self._index].tolist()
        n_v, n_f = len(self.vehicles), len(self.followers)
        p, q = values[:3 * n_v], values[3 * n_v:6 * n_v]
        sep, age = values[6 * n_v:6 * n_v + 3 * n_f], values[6 * n_v + 3 * n_f:]
        acc = self.accumulators
        late = t >= self.settle_time - TIME_EPS
        for f in range(n_f):
            m = F_STRIDE * f
            e = [(p[3 * (f + 1) + i] - p[i]) - sep[3 * f + i] for i in range(3)]
            acc[m + F_FINAL:m + F_FINAL + 3] = e
            s = (e[0] * e[0] + e[1] * e[1]) + e[2] * e[2]
            if late:
                norm = math.sqrt(s)
                acc[m + F_COUNT] += 1.0
                acc[m + F_SUM2] += s
                if not norm <= acc[m + F_MAX]:
                    acc[m + F_MAX] = norm
            for j in range(2):
                a = age[2 * f + j]
                acc[m + F_AGE_SUM + j] += a
                if acc[m + F_SAMPLES] == 0.0 or not a <= acc[m + F_AGE_MAX + j]:
                    acc[m + F_AGE_MAX + j] = a
            acc[m + F_SAMPLES] += 1.0
        self._closest(np.array(q).reshape(n_v, 3), t)
        acc[F_STRIDE * n_f + 4] = t
        base = F_STRIDE * n_f + 5
        index = {f: i for i, f in enumerate(self.followers)}
        for w, window in enumerate(self.windows):
            f = index[window.follower]
            last, now = self._last_age[f], age[2 * f + 1]
            if math.isnan(acc[base + w]) and not math.isnan(last) \
                    and window.start + TIME_EPS < t < window.end - TIME_EPS \
                    and now < last + self.h - TIME_EPS:
                acc[base + w] = t
        self._last_age = [age[2 * f + 1] for f in range(n_f)]

    def _closest(self, p: np.ndarray, t: float) -> None:
        n = len(p)
        if n < 2:
            return
        a, b = self._pairs
        d = p[a] - p[b]
        d2 = (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) + d[:, 2] * d[:, 2]
        i = int(np.argmin(d2))  # the first of the smallest: the first pair
        best = F_STRIDE * len(self.followers)
        if d2[i] < self.accumulators[best]:  # strictly smaller: the earliest step wins
            self.accumulators[best:best + 4] = [d2[i], a[i], b[i], t]

    # --- the compiled loop's form -------------------------------------------------------
    def kernel(self, master: Master) -> CoreKernel:
        """The metrics core on the same inputs; its accumulators become this observer's."""
        spec = metrics_spec(len(self.vehicles), len(self.followers), len(self.windows))
        n_in = len(self._index)
        first_in = spec.first("input")
        values: dict[str, float | int] = {"settle_time": self.settle_time, "h": self.h}
        index = {f: i for i, f in enumerate(self.followers)}
        for w, window in enumerate(self.windows):
            values[f"window[{w + 1},1]"] = float(index[window.follower])
            values[f"window[{w + 1},2]"] = window.start
            values[f"window[{w + 1},3]"] = window.end
        first_out = spec.first("output")

        def finish(core: CoreHandle) -> None:
            self.accumulators[...] = core.reals[first_out:]

        return CoreKernel(block="metrics", spec=spec, parameters=values,
                          in_buf=self._index.tolist(),
                          in_vr=list(range(first_in, first_in + n_in)), out_buf=[],
                          out_vr=[], finish=finish)

    # --- the numbers ------------------------------------------------------------------
    def result(self, *, settle_at_end: bool = False) -> dict[str, Any]:
        """The numbers of the steps seen.

        Parameters
        ----------
        settle_at_end : bool
            When no step reached the settle time, take the statistics over the last step
            (a run a block ended before the settle time).

        Returns
        -------
        dict
            ``followers`` (per follower: rms_after_settle, max_after_settle, final_error,
            final_error_norm, age_states, age_outputs; m and s), ``min_distance``
            (distance, pair, time, or None), ``relay`` (per down window: ``follower``,
            ``down`` [start, end] and the ``time`` the relay took over, s, or None),
            ``time_reached`` (the last step seen, s, or None) and ``settled_samples``
            (the steps in the statistics of the first follower).

        """
        acc = self.accumulators
        followers = {}
        for f, name in enumerate(self.followers):
            m = F_STRIDE * f
            count, samples = acc[m + F_COUNT], acc[m + F_SAMPLES]
            final = acc[m + F_FINAL:m + F_FINAL + 3].tolist() if samples else [math.nan] * 3
            norm = math.sqrt((final[0] * final[0] + final[1] * final[1]) + final[2] * final[2])
            rms, peak = (math.sqrt(acc[m + F_SUM2] / count), acc[m + F_MAX]) if count \
                else (norm, norm) if settle_at_end else (math.nan, math.nan)
            out: dict[str, Any] = {
                "rms_after_settle": _round(rms),
                "max_after_settle": _round(peak),
                "final_error": [_round(v) for v in final],
                "final_error_norm": _round(norm)}
            for j, kind in enumerate(("states", "outputs")):
                out[f"age_{kind}"] = {
                    "mean": _round(acc[m + F_AGE_SUM + j] / samples) if samples else None,
                    "max": _round(acc[m + F_AGE_MAX + j]) if samples else None}
            followers[name] = out
        best = F_STRIDE * len(self.followers)
        closest = None
        if math.isfinite(acc[best]):
            closest = {"distance": _round(math.sqrt(acc[best])),
                       "pair": [self.vehicles[int(acc[best + 1])],
                                self.vehicles[int(acc[best + 2])]],
                       "time": _round(acc[best + 3])}
        relay = [{"follower": w.follower, "down": [w.start, w.end],
                  "time": None if math.isnan(t) else _round(t)}
                 for w, t in zip(self.windows, acc[best + 5:].tolist(), strict=True)]
        last = acc[best + 4]
        settled = int(acc[F_COUNT]) if self.followers else 0
        return {"followers": followers, "min_distance": closest, "relay": relay,
                "time_reached": None if math.isnan(last) else _round(last),
                "settled_samples": settled}


def metrics_spec(vehicles: int, followers: int, windows: int) -> CoreSpec:
    """The metrics core's configuration for these numbers of vehicles, followers, windows."""
    rows: list[tuple[str, str, float | None, str | None]] = [
        ("settle_time", "parameter", 0.0, "s"), ("h", "parameter", 0.01, "s")]
    rows += [(f"window[{w + 1},{j + 1}]", "parameter", 0.0, None)
             for w in range(windows) for j in range(3)]
    for name, count in (("p", vehicles), ("q", vehicles), ("d", followers)):
        rows += [(f"{name}[{v + 1},{i + 1}]", "input", 0.0, "m") for v in range(count)
                 for i in range(3)]
    rows += [(f"age[{f + 1},{j + 1}]", "input", 0.0, "s") for f in range(followers)
             for j in range(2)]
    rows += [(f"follower[{f + 1},{j + 1}]", "output", None, None) for f in range(followers)
             for j in range(F_STRIDE)]
    rows += [(f"closest[{j + 1}]", "output", None, None) for j in range(5)]
    rows += [(f"relay[{w + 1}]", "output", None, "s") for w in range(windows)]
    variables = tuple(Variable(name, "Real", vr, causality, start, unit)
                      for vr, (name, causality, start, unit) in enumerate(rows))
    config = (f"#define MT_N_VEHICLES {vehicles}\n#define MT_N_FOLLOWERS {followers}\n"
              f"#define MT_N_WINDOWS {windows}\n")
    return CoreSpec(identifier="FlightMetrics", description="The flight metrics of a run",
                    variables=variables, core=CORE, feedthrough=False, config=config)
