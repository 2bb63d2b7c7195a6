"""The continuous closed loop of a scenario, solved monolithically with scipy.

The paper's loop with continuous controllers, the same gains as the co-simulation (from
:func:`cosim_formation.scenario.builder.design`), the same commands, separations and
disturbances (as functions of continuous time), and every vehicle's plant as one block of
equations (paper eq. (2), ``"linear"``, or eq. (1), ``"nonlinear"``):

- leader: ``U_L = -K_L (X_L~ - E r(t)) + w_L(t)``;
- follower f: ``U_f = -K_I e_f - K_XF (X_f~ - E d_f(t)) - K_XL X_L~(sigma_s(t)) + w_f(t)``
  with the integrator in continuous time, ``de_f/dt = Y_f~ - Y_L~(sigma_o(t)) - d_f(t)``;

where ``~`` marks a measured signal (the output disturbance added to the positions) and
``w`` the input disturbance. ``sigma_s`` / ``sigma_o`` are the source times of the leader's
states / outputs at the follower (:mod:`cosim_formation.accuracy.source_times`): the links'
delays are exact transport delays, down windows and relaying included; before anything has
arrived a follower holds the leader's initial state, as the channel does.

The delay equations are solved by the method of steps: the flight is cut at every switch
of a command, separation or disturbance (and at the times the leader's switches reach a
follower), at every change of a source time, and into pieces no longer than the shortest
positive delay; on each piece every delayed value lies in a piece already solved and is
read from its dense output (DOP853). A zero delay makes the link instantaneous.

What has no continuous counterpart is refused naming its key: random ``loss`` and a link
``rate`` (a sampled link); ``channel.relay = "shortest"`` with down windows (its routing
is defined on the sampled channel; without down windows it equals ``"newest"``); plant
``parameters`` of a vehicle (the reference knows the equations with mass and g only);
delay compensation (the reference's followers use the delayed data as received).
"""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from cosim_formation.accuracy.source_times import NONE, LinkTimes, Piecewise, source_times
from cosim_formation.blocks.sources.disturbance import disturbance_functions
from cosim_formation.blocks.sources.formation import formation_schedule
from cosim_formation.blocks.sources.timefunctions import TIME_EPS, function_from_terms
from cosim_formation.blocks.units import POSITION_INDEX
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario.builder import design
from cosim_formation.scenario.loader import LoadedScenario

#: the plant equations the reference can use
PLANTS = ("linear", "nonlinear")
#: default tolerances of solve_ivp
RTOL, ATOL = 1e-10, 1e-12
#: break points closer than this (s) are one
MERGE = 1e-7
_POS = np.array(POSITION_INDEX)


@dataclass
class Solution:
    """The continuous flight: dense output over [t0, t_end].

    Attributes
    ----------
    vehicles : tuple of str
        Vehicle names, in scenario order; vehicle i has states ``12 i .. 12 i + 11``.
    pieces : list of (float, float, callable)
        ``(start, stop, dense)`` with ``dense(t)`` the full state vector, shape (n,).

    """

    vehicles: tuple[str, ...]
    pieces: list[tuple[float, float, Callable[[float], np.ndarray]]] = field(
        default_factory=list)

    def __post_init__(self) -> None:
        self._starts: list[float] = [p[0] for p in self.pieces]

    def add(self, start: float, stop: float, dense: Callable[[float], np.ndarray]) -> None:
        """Append the solution on [start, stop]."""
        self.pieces.append((start, stop, dense))
        self._starts.append(start)

    def at(self, t: float) -> np.ndarray:
        """Full state vector at ``t`` (s)."""
        i = max(0, bisect.bisect_right(self._starts, t) - 1)
        start, stop, dense = self.pieces[i]
        return np.asarray(dense(min(max(t, start), stop)), dtype=float)

    def states(self, vehicle: str, times: np.ndarray) -> np.ndarray:
        """Plant states of ``vehicle`` at ``times`` (s), shape (len(times), 12)."""
        i = self.vehicles.index(vehicle)
        times = np.asarray(times, dtype=float)
        which = np.clip(np.searchsorted(self._starts, times, side="right") - 1, 0, None)
        out = np.empty((times.size, 12))
        for p in np.unique(which):
            start, stop, dense = self.pieces[p]
            mask = which == p
            values = np.asarray(dense(np.clip(times[mask], start, stop)), dtype=float)
            out[mask] = values.reshape(-1, times[mask].size).T[:, 12 * i:12 * i + 12]
        return out

    def positions(self, vehicle: str, times: np.ndarray) -> np.ndarray:
        """Plant positions x, y, z of ``vehicle`` at ``times``, shape (len(times), 3), m."""
        return self.states(vehicle, times)[:, _POS]


def plant_rhs(kind: str, mass: float, g: float) -> Callable[[np.ndarray, np.ndarray],
                                                             np.ndarray]:
    """dX/dt of one quadcopter: eq. (2) (``"linear"``) or eq. (1) (``"nonlinear"``)."""
    def linear(x: np.ndarray, u: np.ndarray) -> tuple[float, float, float]:
        return -g * x[8], g * x[10], u[0] / mass

    def nonlinear(x: np.ndarray, u: np.ndarray) -> tuple[float, float, float]:
        a = u[0] / mass + g
        theta, phi = x[8], x[10]
        return (-a * np.sin(theta), a * np.cos(theta) * np.sin(phi),
                a * np.cos(theta) * np.cos(phi) - g)

    if kind not in PLANTS:
        raise ScenarioError(f"continuous reference: plant {kind!r} is not one of {PLANTS}")
    accelerations = linear if kind == "linear" else nonlinear

    def rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        dx = np.empty(12)
        dx[0::2] = x[1::2]
        dx[1], dx[3], dx[5] = accelerations(x, u)  # of vx, vy, vz
        dx[7], dx[9], dx[11] = u[1], u[2], u[3]
        return dx

    return rhs


def link_problems(loaded: LoadedScenario) -> list[str]:
    """What of the scenario the continuous reference cannot carry, by key."""
    sc = loaded.scenario
    problems = []
    for i, k in enumerate(sc.links):
        if k.loss > 0.0:
            problems.append(f"links[{i}].loss: {k.loss}; random loss has no continuous "
                            "reference (allowed: 0)")
        if k.rate is not None:
            problems.append(f"links[{i}].rate: {k.rate} Hz; a sampled link has no continuous "
                            "reference (leave it out: every instant)")
    for i, v in enumerate(sc.vehicles):
        if v.parameters:
            problems.append(f"vehicles[{i}].parameters: {sorted(v.parameters)}; the "
                            "continuous reference knows eq. (1) / (2) with the vehicle's mass "
                            "and g only (leave them out)")
    compensations = [("design.compensation", sc.design.compensation)]
    compensations += [(f"vehicles[{i}].compensation", v.compensation)
                      for i, v in enumerate(sc.vehicles) if v.compensation is not None]
    problems += [f"{key}: {mode!r}; the continuous reference has the controllers without "
                 "compensation (allowed: 'none')" for key, mode in compensations if mode != "none"]
    if sc.channel.relay == "shortest" and any(k.down for k in sc.links):
        problems.append("channel.relay: 'shortest' with down windows has no continuous "
                        "reference (allowed: 'newest' or 'none', or no down windows)")
    return problems


class ContinuousLoop:
    """The scenario's continuous closed loop.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario (its ``[design]`` gives the gains).
    plant : {"linear", "nonlinear"}
        The plant equations of every vehicle.

    Raises
    ------
    ScenarioError
        For a feature that has no continuous reference (see :func:`link_problems`).

    """

    def __init__(self, loaded: LoadedScenario, *, plant: str) -> None:
        problems = link_problems(loaded)
        if problems:
            raise ScenarioError(f"{loaded.path}: no continuous reference for this scenario:\n"
                                + "\n".join(f"  {p}" for p in problems))
        sc = self.scenario = loaded.scenario
        self.t_end = sc.simulation.stop_time
        leader_design, follower_designs = design(loaded)
        self.leader = sc.leader.name
        self.vehicles = tuple(v.name for v in sc.vehicles)
        self.followers = tuple(f.name for f in sc.followers)
        g = sc.design.g
        self.rhs = {v.name: plant_rhs(plant, v.mass, g) for v in sc.vehicles}
        self.K_L = np.asarray(leader_design.K, dtype=float)
        self.E_L = np.asarray(leader_design.E, dtype=float)
        self.gains = {f: tuple(np.asarray(m, dtype=float) for m in
                               (d.K_I, d.K_XF, d.K_XL, d.E))
                      for f, d in follower_designs.items()}
        self.command = [function_from_terms(getattr(sc.command, a)) for a in "xyz"]
        self.w = {v: disturbance_functions(sc.disturbances.input, v, 4) for v in self.vehicles}
        self.v_out = {v: disturbance_functions(sc.disturbances.output, v, 3)
                      for v in self.vehicles}
        self._separations()
        self.x0 = np.zeros(12 * len(self.vehicles) + 3 * len(self.followers))
        for i, v in enumerate(sc.vehicles):
            self.x0[12 * i + _POS] = v.position
        self.leader_initial = self.x0[12 * self.vehicles.index(self.leader):][:12].copy()
        self.sigma = self._source_times()

    # --- inputs as functions of time ----------------------------------------------------
    def _separations(self) -> None:
        schedule = formation_schedule(self.scenario.formation)
        self.switch_times = [t for t, _ in schedule]
        current = {f: np.asarray(schedule[0][1][f], dtype=float) for f in self.followers}
        self.table = []
        for _, sep in schedule:
            current = {**current, **{f: np.asarray(v, dtype=float) for f, v in sep.items()}}
            self.table.append(current)

    def separation(self, f: str, t: float) -> np.ndarray:
        """d_f(t), m (the geometry switched at the last switch time <= t)."""
        row = bisect.bisect_right(self.switch_times, t + 1e-9) - 1
        return self.table[max(row, 0)][f]

    def measured_offset(self, v: str, t: float) -> np.ndarray:
        """Output disturbance of ``v`` at ``t`` on x, y, z, m."""
        return np.array([fn.value_at(t) for fn in self.v_out[v]])

    def _source_times(self) -> dict[tuple[str, str], Piecewise]:
        sc = self.scenario
        relay = sc.channel.relay != "none"
        result = {}
        for stream in ("states", "outputs"):
            links = [LinkTimes(k.sender, k.receiver, getattr(k, f"delay_{stream}"),
                               tuple((w.start, self.t_end + 1.0 if w.end is None else w.end)
                                     for w in k.down)) for k in sc.links]
            sigma = source_times(links, origin=self.leader, nodes=self.vehicles, t0=0.0,
                                 t_end=self.t_end, relay=relay)
            for f in self.followers:
                result[(f, stream)] = sigma[f]
        return result

    # --- break points -------------------------------------------------------------------
    def _own_switches(self) -> set[float]:
        times = set(self.switch_times)
        for fn in self.command:
            times.update(fn.switch_times())
        for v in self.vehicles:
            for fn in [*self.w[v], *self.v_out[v]]:
                times.update(fn.switch_times())
        return times

    def break_points(self) -> list[float]:
        """Times where some input of the loop switches or changes its law, s, sorted."""
        own = self._own_switches()
        times = set(own)
        for sigma in self.sigma.values():
            for a, b, lag in sigma.lag_segments():
                times.add(a)
                if lag is not None:  # a switch of the leader reaches the follower later
                    times.update(s + lag for s in own if a < s + lag < b)
        merged: list[float] = []
        for t in sorted(t for t in times if 0.0 < t < self.t_end):
            if not merged or t - merged[-1] > MERGE:
                merged.append(t)
        return merged

    def max_piece(self) -> float:
        """Longest piece of the method of steps: the shortest positive lag, s."""
        lags = [lag for sigma in self.sigma.values() for _, _, lag in sigma.lag_segments()
                if lag is not None and lag > 0.0]
        return min(lags) if lags else np.inf

    # --- the equations ------------------------------------------------------------------
    def _received(self, f: str, stream: str, t: float, x: np.ndarray, past: Solution
                  ) -> np.ndarray:
        s = self.sigma[(f, stream)](t)
        if s <= NONE / 2:
            return self.leader_initial
        i = self.vehicles.index(self.leader)
        state = x[12 * i:12 * i + 12] if s >= t - 1e-12 else past.at(s)[12 * i:12 * i + 12]
        measured = state.copy()
        measured[_POS] += self.measured_offset(self.leader, s)
        return measured

    def derivative(self, t: float, x: np.ndarray, past: Solution) -> np.ndarray:
        """dx/dt of the whole loop at ``t``; ``past`` holds the solution before t."""
        dx = np.empty_like(x)
        n_v = len(self.vehicles)
        for i, v in enumerate(self.vehicles):
            xi = x[12 * i:12 * i + 12]
            measured = xi.copy()
            measured[_POS] += self.measured_offset(v, t)
            if v == self.leader:
                r = np.array([fn.value_at(t) for fn in self.command])
                u = -self.K_L @ (measured - self.E_L @ r)
            else:
                j = self.followers.index(v)
                K_I, K_XF, K_XL, E = self.gains[v]
                e = x[12 * n_v + 3 * j:12 * n_v + 3 * j + 3]
                d = self.separation(v, t)
                xl = self._received(v, "states", t, x, past)
                yl = self._received(v, "outputs", t, x, past)[_POS]
                u = -K_I @ e - K_XF @ (measured - E @ d) - K_XL @ xl
                dx[12 * n_v + 3 * j:12 * n_v + 3 * j + 3] = measured[_POS] - yl - d
            u = u + np.array([fn.value_at(t) for fn in self.w[v]])
            dx[12 * i:12 * i + 12] = self.rhs[v](xi, u)
        return dx

    def solve(self, *, rtol: float = RTOL, atol: float = ATOL) -> Solution:
        """Solve the loop over the whole flight by the method of steps.

        Returns
        -------
        Solution

        """
        edges = [0.0, *self.break_points(), self.t_end]
        longest = self.max_piece()
        solution = Solution(self.vehicles)
        x = self.x0.copy()
        for a, b in itertools.pairwise(edges):
            pieces = max(1, int(np.ceil((b - a) / longest * (1.0 + 1e-12)))) \
                if np.isfinite(longest) else 1
            cuts = np.linspace(a, b, pieces + 1)
            for lo, hi in itertools.pairwise(cuts):
                # a switch at hi must not be seen inside the piece: the inputs (and the
                # source times) are read at most 2 TIME_EPS before hi
                inside = max(lo, hi - 2.0 * TIME_EPS)
                sol = solve_ivp(lambda t, y, lo=lo, inside=inside: self.derivative(
                                    min(max(t, lo), inside), y, solution),
                                (lo, hi), x, method="DOP853", rtol=rtol, atol=atol,
                                dense_output=True)
                if not sol.success:  # pragma: no cover - DOP853 on a smooth piece
                    raise ScenarioError(f"continuous reference: solve_ivp failed on "
                                        f"[{lo}, {hi}] s: {sol.message}")
                solution.add(float(lo), float(hi), sol.sol)
                x = sol.y[:, -1]
        return solution
