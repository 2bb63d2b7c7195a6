"""Gauss-Seidel stepping: the blocks advance one after another in the diagram's order.

With ``Master(..., algorithm="gauss-seidel")`` the order is the order in which the blocks
were added to the diagram; :meth:`~cosim_formation.master.diagram.Diagram.check` (called
with ``sequential=True``) refuses it unless every block comes after the blocks that feed it
through a direct-feedthrough input. A run is then::

    output(t_0)             every block, in the diagram's order
    (the recorder samples at t_0)
    for k = 0, 1, ..., N-1, one sweep in the diagram's order; for each block b:
        update(t_k, p*h)    when b is stateful and due at k (k % p == 0)
        output(t_{k+1})     when b emits and is due at k+1 ((k+1) % p == 0)
    (the recorder samples at t_{k+1} after the whole sweep)

So block b advances over [t_k, t_{k+1}] with the inputs as they are in the buffer when its
turn comes: the outputs of the blocks before it are already those of t_{k+1}, those of the
blocks after it still those of t_k. Its output at t_{k+1} is written right after its own
update, and its feedthrough inputs are by then all at t_{k+1} (the order is checked), so
every recorded row holds the outputs of one time. A block of period p > 1 updates at its
place in the sweep of the steps k with k % p == 0 (over p*h) and writes its outputs in the
sweep that ends at its next due step. A block that raises
:class:`~cosim_formation.master.block.EndRun` in its update at t_k ends the run, as under
Jacobi: after completing its step (``completed``) the sweep goes on and t_{k+1} is the last
row; otherwise the rows up to t_k are the result (the blocks stepped before it in that
sweep have advanced, but t_{k+1} is not recorded).

Jacobi (:mod:`cosim_formation.master.simulation`) reads every input at t_k; the two
algorithms give the same result for a diagram in which no stateful block reads, directly or
through feedthrough blocks, a stateful block stepped before it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from cosim_formation.errors import EndRun
from cosim_formation.master.block import Block


@dataclass(frozen=True)
class Call:
    """One call of a sweep: ``update(t_k, span)`` or, when ``span`` is None, ``output(t_{k+1})``."""

    function: Callable[..., None]
    span: float | None
    block: Block


def sweeps(blocks: tuple[Block, ...], *, step: float, period: int) -> list[list[Call]]:
    """The calls of the sweep from step k to k+1 for each residue r = k % ``period``.

    Parameters
    ----------
    blocks : tuple of Block
        In the diagram's (checked) order; read after the blocks started, so a block may have
        installed faster ``output`` / ``update`` callables.
    step : float
        Base step h, s.
    period : int
        Hyper-period L of the block periods, in base steps.

    Returns
    -------
    list of list of Call
        ``L`` lists, each in the diagram's order.

    """
    plan = []
    for r in range(period):
        calls = []
        for b in blocks:
            if b.stateful and r % b.period == 0:
                calls.append(Call(b.update, b.period * step, b))
            if b.emits and (r + 1) % b.period == 0:
                calls.append(Call(b.output, None, b))
        plan.append(calls)
    return plan


@dataclass(slots=True)
class SweepPosition:
    """Where a sweep is (the call being made and its time), for the error message."""

    call: Call | None = None
    k: int = 0
    time: float = 0.0

    @property
    def phase(self) -> str:
        """``"update"`` or ``"output"`` (``"observe"`` between the calls: the observers)."""
        if self.call is None:
            return "observe"
        return "output" if self.call.span is None else "update"

    @property
    def block(self) -> Block | None:
        """The block whose call is being made."""
        return None if self.call is None else self.call.block


def run_sweeps(plan: list[list[Call]], *, t0: float, h: float, n: int,
               after_sweep: Callable[[int], None], where: SweepPosition) -> None:
    """Make the sweeps of steps 0..n-1; ``after_sweep(k + 1)`` follows each.

    Parameters
    ----------
    plan : list of list of Call
        From :func:`sweeps`.
    t0, h : float
        Start time and base step, s.
    n : int
        Number of steps.
    after_sweep : callable
        Called with the step count k+1 once every block of the sweep is at t_{k+1}
        (the observers: finite check, recorder, ...).
    where : SweepPosition
        Updated before each call, so that a failure can be attributed.

    """
    period = len(plan)
    for k in range(n):
        t = t0 + k * h
        t1 = t0 + (k + 1) * h
        where.k, where.time = k, t
        ending: EndRun | None = None
        for call in plan[k % period]:
            where.call = call
            if call.span is None:
                where.k, where.time = k + 1, t1
                call.function(t1)
            else:
                where.k, where.time = k, t
                try:
                    call.function(t, call.span)
                except EndRun as end:
                    if not end.completed:
                        raise
                    ending = ending or end  # the sweep goes on, its row is recorded
        where.call = None
        where.k, where.time = k + 1, t1
        after_sweep(k + 1)
        if ending is not None:
            raise ending
