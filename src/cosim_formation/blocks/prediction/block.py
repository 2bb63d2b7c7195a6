"""Delay compensation between the channel and the followers' controllers.

:class:`LeaderPrediction` turns the leader's data as each follower holds it (a sample and
its age, from the channel) into an estimate of the leader's present state and position,
with the modes of :mod:`cosim_formation.control.compensation`. It sits on the path from
the channel to the controllers and sees nothing of the followers: the prediction is a
feed-forward of received signals and leaves the followers' closed loops as designed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim_formation.blocks.prediction.spec import (
    PREDICTING_MODES,
    PredictionLayout,
    prediction_parameters,
    prediction_spec,
)
from cosim_formation.blocks.units import (
    COMMAND_STREAM_UNITS,
    OUTPUT_UNITS,
    POSITION_INDEX,
    STATE_UNITS,
)
from cosim_formation.control.compensation import LeaderPredictor
from cosim_formation.errors import BlockParameterError, DiagramError
from cosim_formation.loop.kernels import Kernel, Slots
from cosim_formation.master.block import Block, Gather, Port, stack_views
from cosim_formation.master.forms import CoreForm


class LeaderPrediction(Block):
    """The leader's present state and position for followers of one compensation mode.

    Inputs per follower ``f``: ``{f}__xl`` (12,) and ``{f}__yl`` (3,) the leader's state
    and position as received, ``{f}__xl_age`` and ``{f}__yl_age`` their ages (s) and, for
    ``"model"``, ``{f}__c`` (6,) the leader's command stream ``[r, dr/dt]`` received with
    the state. Outputs: ``{f}__xl_hat`` (12,) and ``{f}__yl_hat`` (3,), the estimates at
    ``t``.

    - ``"velocity"``: ``p + a v`` for the positions of each sample, ``v`` the velocity of
      the state sample; the other states as received (in place, the numbers of
      :func:`~cosim_formation.control.compensation.extrapolate`).
    - ``"model"``: the leader's sampled closed loop from the state sample and the command
      over the state's age (:class:`~cosim_formation.control.compensation.LeaderPredictor`);
      the position is that of the predicted state.

    Parameters
    ----------
    name : str
        Block name.
    mode : {"velocity", "model"}
        The compensation.
    followers : sequence of str
        The followers, in the order of the ports.
    predictor : LeaderPredictor, optional
        The leader's model (required for ``"model"``).

    """

    def __init__(self, name: str, *, mode: str, followers: Sequence[str],
                 predictor: LeaderPredictor | None = None) -> None:
        if mode not in PREDICTING_MODES:
            raise BlockParameterError(f"block {name!r}: mode {mode!r}; allowed "
                                      f"{PREDICTING_MODES}")
        if mode == "model" and predictor is None:
            raise BlockParameterError(f"block {name!r}: mode 'model' needs the leader's "
                                      "predictor")
        self.mode = mode
        self.followers = tuple(followers)
        self.predictor = predictor
        inputs = []
        for f in self.followers:
            inputs += [Port(f"{f}__xl", (12,), STATE_UNITS), Port(f"{f}__yl", (3,), OUTPUT_UNITS),
                       Port(f"{f}__xl_age", (), "s"), Port(f"{f}__yl_age", (), "s")]
            if mode == "model":
                inputs.append(Port(f"{f}__c", (6,), COMMAND_STREAM_UNITS))
        outputs = [Port(f"{f}__xl_hat", (12,), STATE_UNITS) for f in self.followers]
        outputs += [Port(f"{f}__yl_hat", (3,), OUTPUT_UNITS) for f in self.followers]
        super().__init__(name, inputs=inputs, outputs=outputs,
                         feedthrough=[p.name for p in inputs])
        self._positions = np.asarray(POSITION_INDEX, dtype=np.intp)

    def on_bind(self) -> None:
        """Gather the inputs into (n, ...) arrays; view the outputs as (n, 12), (n, 3)."""
        fs = self.followers
        ports = ("xl", "yl", "xl_age", "yl_age") + (("c",) if self.mode == "model" else ())
        self._in = {p: Gather([self.u[f"{f}__{p}"].reshape(-1) for f in fs]) for p in ports}
        xl = stack_views([self.y[f"{f}__xl_hat"] for f in fs])
        yl = stack_views([self.y[f"{f}__yl_hat"] for f in fs])
        if xl is None or yl is None:  # pragma: no cover - one block's outputs are side by side
            raise DiagramError(f"block {self.name!r}: the outputs are not laid out in order")
        self._xl, self._yl = xl, yl
        self._shift = np.empty((len(fs), 3))

    def output(self, t: float) -> None:
        """Write every follower's estimate of the leader at ``t``."""
        xl, yl = self._in["xl"](), self._in["yl"]()
        xl_age = self._in["xl_age"]()
        out_x, out_y = self._xl, self._yl
        if self.mode == "velocity":
            # extrapolate() in place: positions (0, 2, 4) + age * velocities (1, 3, 5)
            velocity, shift = xl[:, 1:6:2], self._shift
            out_x[...] = xl
            np.multiply(velocity, xl_age, out=shift)
            out_x[:, 0:5:2] += shift
            np.multiply(velocity, self._in["yl_age"](), out=shift)
            np.add(yl, shift, out=out_y)
        else:
            self._predict(xl, self._in["c"](), xl_age[:, 0], out_x)
            np.take(out_x, self._positions, axis=1, out=out_y)

    def _predict(self, xl: np.ndarray, c: np.ndarray, ages: np.ndarray, out: np.ndarray
                 ) -> None:
        """``out[i] = predictor.predict(xl[i], c[i], ages[i])``, one product per distinct age."""
        predictor = self.predictor
        assert predictor is not None
        steps = [predictor.steps(a) for a in ages.tolist()]
        z = np.concatenate([xl, c], axis=1)
        if len(set(steps)) == 1:
            np.matmul(z, predictor.rows(steps[0]).T, out=out)
            return
        for n in set(steps):
            rows = [i for i, m in enumerate(steps) if m == n]
            out[rows] = z[rows] @ predictor.rows(n).T

    def core_form(self, *, step: float) -> CoreForm:
        """The prediction core of this mode and these followers, with the predictor."""
        layout = PredictionLayout(mode=self.mode, followers=self.followers)
        return CoreForm(prediction_spec(layout),
                        prediction_parameters(layout, predictor=self.predictor), update=False)

    def kernels(self, slots: Slots, *, step: float) -> Sequence[Kernel] | None:
        """The core in the compiled loop for ``"velocity"`` (the same bits as the Python).

        ``"model"`` stays in Python: its matrix products are BLAS's, summed in another
        order than the core's index order, so the two differ in the last bits.
        """
        if self.mode == "model":
            return None
        return super().kernels(slots, step=step)
