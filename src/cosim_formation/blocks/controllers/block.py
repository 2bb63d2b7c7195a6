"""The sampled controllers: the leader's pole placement and the followers' LQR-PI.

Both are evaluated at every communication point and held over the step (zero-order hold,
docs/master.md, "One step"):

- :class:`LeaderController`: ``U = -K_L (X - E r)`` (no state);
- :class:`FollowerController`: paper eq. (21),
  ``U = -K_I e_y - K_XF (X_F - E d) - K_XL X_L``, with the integrator state advanced by
  forward Euler over the step, ``e_y(t_k+h) = e_y(t_k) + h (Y_F - Y_L - d)(t_k)``, where
  X_L and Y_L are the leader's states and outputs as received over the channel.

The gains come from :mod:`cosim_formation.control`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from cosim_formation.blocks.controllers.fmu import followers_form, leader_form, named_gains
from cosim_formation.blocks.units import INPUT_UNITS, OUTPUT_UNITS, POSITION_INDEX, STATE_UNITS
from cosim_formation.control.follower import FollowerDesign
from cosim_formation.control.leader import LeaderDesign
from cosim_formation.errors import DiagramError
from cosim_formation.loop.kernels import (
    LinearKernel,
    Slots,
    dense_rows,
    gain_terms,
    kept_terms,
    side_by_side,
)
from cosim_formation.master.block import Block, Gather, Port, stack_views
from cosim_formation.master.forms import FmuForm

#: unit of the integrated tracking error e_y
INTEGRAL_UNITS = ("m.s", "m.s", "m.s")


class LeaderController(Block):
    """Pole-placement tracking of the command: ``U = -K_L (X - E r)``.

    Inputs: ``r`` (3,) command, m; ``x`` (12,) the leader's state. Output: ``U`` (4,).

    Parameters
    ----------
    name : str
        Block name.
    design : LeaderDesign
        The leader's gain K_L (4x12) and embedding E (12x3).

    """

    def __init__(self, name: str, *, design: LeaderDesign) -> None:
        super().__init__(name, inputs=[Port("r", (3,), OUTPUT_UNITS),
                                       Port("x", (12,), STATE_UNITS)],
                         outputs=[Port("U", (4,), INPUT_UNITS)], feedthrough=["r", "x"])
        self.design = design
        self.K = np.array(design.K, dtype=float)
        self.KE = self.K @ np.asarray(design.E, dtype=float)
        self._scratch = np.empty(4)

    def on_bind(self) -> None:
        """Cache the views."""
        self._r, self._x, self._U = self.u["r"], self.u["x"], self.y["U"]

    def kernels(self, slots: Slots, *, step: float) -> list[LinearKernel]:
        """``U = [K E, -K] [r, x]`` as a linear map for the compiled loop (gain ``K``)."""
        d = np.hstack([self.KE, -self.K])
        made = side_by_side(gain_terms("K", self.K, right=self.design.E),
                            gain_terms("K", self.K, factor=-1.0))
        return [LinearKernel(y_dst=slots("U"), y_rows=dense_rows(d, slots("r") + slots("x")),
                             gains=named_gains("K", self.K), y_gains=kept_terms(d, made))]

    def fmu_form(self, *, step: float) -> FmuForm:
        """One ``LeaderStateFeedback`` FMU with this gain."""
        return leader_form(self.name, self.design)

    def output(self, t: float) -> None:
        """Write U at ``t``."""
        np.dot(self.KE, self._r, out=self._U)
        np.dot(self.K, self._x, out=self._scratch)
        self._U -= self._scratch


class FollowerController(Block):
    """LQR-PI follower, paper eq. (21), with its integrator e_y as state.

    Inputs: ``x`` (12,) the follower's own state; ``xl`` (12,) the leader's state and
    ``yl`` (3,) its outputs, as received; ``d`` (3,) the desired separation, m.
    Outputs: ``U`` (4,); ``e_y`` (3,) the integrator state, m*s.

    Parameters
    ----------
    name : str
        Block name.
    design : FollowerDesign
        Gains K_I (4x3), K_XF (4x12), K_XL (4x12) and embedding E (12x3).

    """

    def __init__(self, name: str, *, design: FollowerDesign) -> None:
        super().__init__(
            name,
            inputs=[Port("x", (12,), STATE_UNITS), Port("xl", (12,), STATE_UNITS),
                    Port("yl", (3,), OUTPUT_UNITS), Port("d", (3,), OUTPUT_UNITS)],
            outputs=[Port("U", (4,), INPUT_UNITS), Port("e_y", (3,), INTEGRAL_UNITS)],
            feedthrough=["x", "xl", "d"],
        )
        self.K_I = np.array(design.K_I, dtype=float)
        self.K_XF = np.array(design.K_XF, dtype=float)
        self.K_XL = np.array(design.K_XL, dtype=float)
        self.design_E = np.asarray(design.E, dtype=float)
        self.K_XFE = self.K_XF @ self.design_E
        self._positions = np.asarray(POSITION_INDEX, dtype=np.intp)
        self.e_y = np.zeros(3)
        self._scratch = np.empty(4)
        self._rate = np.empty(3)

    def on_bind(self) -> None:
        """Cache the views."""
        u = self.u
        self._x, self._xl, self._yl, self._d = u["x"], u["xl"], u["yl"], u["d"]
        self._U, self._e = self.y["U"], self.y["e_y"]

    def initialize(self, t0: float) -> None:
        """Start with a zero integrator."""
        self.e_y = np.zeros(3)

    def output(self, t: float) -> None:
        """Write U and e_y at ``t``."""
        U, s = self._U, self._scratch
        np.dot(self.K_XFE, self._d, out=U)
        np.dot(self.K_I, self.e_y, out=s)
        U -= s
        np.dot(self.K_XF, self._x, out=s)
        U -= s
        np.dot(self.K_XL, self._xl, out=s)
        U -= s
        self._e[...] = self.e_y

    def update(self, t: float, h: float) -> None:
        """Advance e_y over ``h`` (s) by forward Euler with the inputs at ``t``."""
        rate = self._rate
        np.take(self._x, self._positions, out=rate)
        rate -= self._yl
        rate -= self._d
        rate *= h
        self.e_y += rate

    def kernels(self, slots: Slots, *, step: float) -> list[LinearKernel]:
        """Eq. (21) and the forward-Euler integrator as a linear map with state."""
        return [follower_kernel(slots, "", self.K_I, self.K_XF, self.K_XL, self.design_E,
                                state=self.e_y, order=("K_XFE", "K_XF", "K_XL", "K_I"))]

    def get_state(self) -> Any:
        """Return a copy of e_y."""
        return self.e_y.copy()

    def set_state(self, state: Any) -> None:
        """Restore e_y."""
        self.e_y = np.array(state, dtype=float).reshape(3)


class FollowerControllers(Block):
    """The LQR-PI controllers of many followers (paper eq. 21), evaluated together as arrays.

    The same law as :class:`FollowerController`, for followers ``f`` in one block: inputs
    ``{f}__x`` (12,), ``{f}__xl`` (12,), ``{f}__yl`` (3,), ``{f}__d`` (3,); outputs
    ``{f}__U`` (4,) and ``{f}__e_y`` (3,) (all the U ports first, then all the e_y ports,
    so each kind lies in one (n, 4) / (n, 3) array of the master's buffer). With
    ``Z = [d, e_y, x, xl]`` (n, 30) per follower, ``U = Z G^T`` with
    ``G = [K_XF E, -K_I, -K_XF, -K_XL]``: one matrix product for all followers that share
    a design (the products are summed in another order than in :class:`FollowerController`,
    so U may differ in the last bits). The integrators advance by forward Euler,
    ``e_y += h (Y_F - Y_L - d)``, as there.

    Parameters
    ----------
    name : str
        Block name.
    designs : mapping of str to FollowerDesign
        Follower name -> its design, in the order of the ports.

    """

    def __init__(self, name: str, *, designs: dict[str, FollowerDesign]) -> None:
        self.followers = tuple(designs)
        self.designs = tuple(designs.values())
        inputs = []
        for f in self.followers:
            inputs += [Port(f"{f}__x", (12,), STATE_UNITS), Port(f"{f}__xl", (12,), STATE_UNITS),
                       Port(f"{f}__yl", (3,), OUTPUT_UNITS), Port(f"{f}__d", (3,), OUTPUT_UNITS)]
        outputs = [Port(f"{f}__U", (4,), INPUT_UNITS) for f in self.followers]
        outputs += [Port(f"{f}__e_y", (3,), INTEGRAL_UNITS) for f in self.followers]
        feed = [p.name for p in inputs if not p.name.endswith("__yl")]
        super().__init__(name, inputs=inputs, outputs=outputs, feedthrough=feed)
        gains = np.stack([gain_matrix(d) for d in designs.values()]) if designs else \
            np.zeros((0, 4, 30))
        self.shared = bool(len(gains)) and bool(np.all(gains == gains[:1]))
        self.G = gains
        self._GT = gains[0].T.copy() if self.shared else None
        n = len(self.followers)
        Z = np.zeros((n, 30))
        self._Z = Z
        # the integrators live in Z (a view): output() does not copy them
        self.e_y = Z[:, 3:6]
        self._Zd, self._Zx, self._Zxl = Z[:, 0:3], Z[:, 6:18], Z[:, 18:30]
        self._Zpos = self._Zx[:, 0:5:2]
        self._rate = np.empty((n, 3))
        self._z_time = math.nan

    def on_bind(self) -> None:
        """Gather the inputs into (n, ...) arrays and view the outputs as (n, 4), (n, 3)."""
        fs = self.followers
        self._x, self._xl, self._yl, self._d = (
            Gather([self.u[f"{f}__{p}"] for f in fs]) for p in ("x", "xl", "yl", "d"))
        U = stack_views([self.y[f"{f}__U"] for f in fs])
        e = stack_views([self.y[f"{f}__e_y"] for f in fs])
        if U is None or e is None:  # pragma: no cover - one block's outputs are side by side
            raise DiagramError(f"block {self.name!r}: the outputs are not laid out in order")
        self._U, self._e = U, e
        # inputs already laid out as one array are read in place, without a call
        self._into = [(dst, g.array if not g.copies else g) for dst, g in
                      ((self._Zd, self._d), (self._Zx, self._x), (self._Zxl, self._xl))]
        self._yl_now = self._yl.array if not self._yl.copies else None

    def initialize(self, t0: float) -> None:
        """Start with zero integrators."""
        self.e_y[...] = 0.0
        self._z_time = math.nan

    def output(self, t: float) -> None:
        """Write every U and e_y at ``t``."""
        for dst, src in self._into:
            dst[...] = src if isinstance(src, np.ndarray) else src()
        if self._GT is not None:
            np.matmul(self._Z, self._GT, out=self._U)
        else:
            np.matmul(self.G, self._Z[:, :, None], out=self._U[:, :, None])
        self._e[...] = self.e_y
        self._z_time = t

    def update(self, t: float, h: float) -> None:
        """Advance every e_y over ``h`` (s) by forward Euler with the inputs at ``t``."""
        rate = self._rate
        if t == self._z_time and self.held_inputs:  # the inputs at t are in Z since output(t)
            positions, d = self._Zpos, self._Zd
        else:
            positions, d = self._x()[:, 0:5:2], self._d()
        yl = self._yl_now if self._yl_now is not None else self._yl()
        np.subtract(positions, yl, out=rate)
        rate -= d
        rate *= h
        self.e_y += rate

    def kernels(self, slots: Slots, *, step: float) -> list[LinearKernel]:
        """Each follower's eq. (21) and integrator as a linear map with state."""
        return [follower_kernel(slots, f"{f}__", *(np.asarray(g, dtype=float) for g in
                                                  (d.K_I, d.K_XF, d.K_XL, d.E)),
                                state=self.e_y[j], order=("K_XFE", "K_I", "K_XF", "K_XL"))
                for j, (f, d) in enumerate(zip(self.followers, self.designs, strict=True))]

    def fmu_form(self, *, step: float) -> FmuForm:
        """A ``FollowerFeedback`` and a ``TrackingErrorIntegrator`` FMU per follower."""
        return followers_form(self.followers, self.designs)

    def get_state(self) -> Any:
        """Return a copy of the integrators, shape (n, 3)."""
        return self.e_y.copy()

    def set_state(self, state: Any) -> None:
        """Restore the integrators."""
        self.e_y[...] = np.array(state, dtype=float).reshape(len(self.followers), 3)


def follower_kernel(slots: Slots, prefix: str, K_I: np.ndarray, K_XF: np.ndarray,
                    K_XL: np.ndarray, E: np.ndarray, *, state: np.ndarray,
                    order: tuple[str, ...]) -> LinearKernel:
    """Eq. (21) of the follower of ports ``{prefix}d`` .. and its integrator, a linear map.

    The output's gain blocks, summed in ``order``: ``K_XFE`` = K_XF E (on d), ``K_I`` =
    -K_I (e_y, the ``state``: operands -1, -2, -3), ``K_XF`` = -K_XF (X_F), ``K_XL`` =
    -K_XL (X_L); the gains named ``{prefix}K_I[i,j]``, ``..K_XF[i,j]``, ``..K_XL[i,j]``.
    The integrator's rate is ``(x_pos - yl) - d``, the order of the controllers' update.
    """
    d, x, xl, yl = (slots(f"{prefix}{p}") for p in ("d", "x", "xl", "yl"))
    blocks = {"K_XFE": (K_XF @ E, d, gain_terms(f"{prefix}K_XF", K_XF, right=E)),
              "K_I": (-K_I, [-1, -2, -3], gain_terms(f"{prefix}K_I", K_I, factor=-1.0)),
              "K_XF": (-K_XF, x, gain_terms(f"{prefix}K_XF", K_XF, factor=-1.0)),
              "K_XL": (-K_XL, xl, gain_terms(f"{prefix}K_XL", K_XL, factor=-1.0))}
    gains = np.hstack([blocks[name][0] for name in order])
    rows = dense_rows(gains, [o for name in order for o in blocks[name][1]])
    rows += [[(1.0, -1 - i)] for i in range(3)]
    made = side_by_side(*(blocks[name][2] for name in order))
    named = {**named_gains(f"{prefix}K_I", K_I), **named_gains(f"{prefix}K_XF", K_XF),
             **named_gains(f"{prefix}K_XL", K_XL)}
    rates = [[(1.0, x[p]), (-1.0, yl[i]), (-1.0, d[i])] for i, p in enumerate(POSITION_INDEX)]
    return LinearKernel(y_dst=slots(f"{prefix}U") + slots(f"{prefix}e_y"), y_rows=rows,
                        state=state, x_rows=rates, euler=True, gains=named,
                        y_gains=kept_terms(gains, made) + [[()] for _ in range(3)])


def gain_matrix(design: FollowerDesign) -> np.ndarray:
    """``G = [K_XF E, -K_I, -K_XF, -K_XL]`` (4, 30): U = G [d, e_y, X_F, X_L] (eq. 21)."""
    K_XF = np.asarray(design.K_XF, dtype=float)
    return np.hstack([K_XF @ np.asarray(design.E, dtype=float),
                      -np.asarray(design.K_I, dtype=float), -K_XF,
                      -np.asarray(design.K_XL, dtype=float)])
