"""The block protocol: what every block of a diagram offers, FMU or Python.

A block has a unique ``name``, ordered input and output :class:`Port` s (name, shape, unit,
dtype), the set of its inputs with *direct feedthrough*, a ``period`` (a whole multiple of
the master's base step h) and explicit state. Signals are numpy arrays: ``float64`` unless a
port declares another :data:`DTYPES` entry (an FMU's integers, booleans, strings, binaries).

Signal storage
--------------
The master owns one flat ``float64`` buffer holding every output port of the diagram; the
outputs of one block lie side by side in declaration order. Before a run it calls
:meth:`Block.bind`, which gives the block

- ``self.y[name]``: a writable view of each output port's slot, shape ``port.shape``
  (a 0-d array for a scalar port: write ``y[...] = value``, read ``float(y)``);
- ``self.u[name]``: a read-only view of the slot of the output wired to each input, same
  shape. An input *is* its source's output: there is no copy, so an input always shows the
  source's value as last written.

The views stay valid for the whole run; cache them in :meth:`Block.on_bind` rather than
looking them up in the dicts on every step. A port of another dtype than ``float64`` has
its own array of that dtype (``object`` holding ``str`` or ``bytes`` for strings and
binaries) instead of a slot of the flat buffer; the views work the same way.

Order of calls
--------------
With t_k = t0 + k*h (k a whole number, never a running sum) a run is::

    bind(...) ; on_bind()                       every block, before the run
    initialize(t0)                              every block, in feedthrough order
    for k = 0, 1, ..., N:
        output(t_k)        blocks due at k, in feedthrough (topological) order
        (the recorder samples every output at t_k)
        if k == N: stop
        update(t_k, p*h)   stateful blocks due at k, any order (Jacobi)
    terminate()                                 every block, always (also after an error)

A block with period p is *due* at the steps k with k % p == 0. Between its runs its outputs
are held (the master never touches an output slot; only the block writes it), and its
update advances its state over the whole interval p*h with the inputs it read at t_k.

Contract of each phase:

- :meth:`Block.output` computes the block's outputs at t_k from its state and, for the
  inputs in ``feedthrough`` only, from the inputs at t_k. When it runs, every block that
  feeds it through a feedthrough input has already written its outputs for t_k. It may read
  non-feedthrough inputs only as they were (no ordering is promised for them), and it must
  not change the state.
- :meth:`Block.update` advances the state from t_k to t_k + p*h with the inputs held at
  their t_k values (zero-order hold). It must **not** write outputs: the new outputs appear
  at the next :meth:`Block.output`. Because no update writes a signal, all stateful blocks
  (FMUs and Python alike) see the same inputs at t_k: they are stepped together (Jacobi).
- A block may end the run early, as complete, by raising :class:`EndRun` from
  :meth:`Block.update` at t_k (an FMU that asks to terminate the simulation): when it
  completed its step (``completed``), the master completes the step (the other updates
  at t_k) and records t_{k+1}, the step in which the block ended the run; otherwise the
  rows end at t_k. Every block is terminated normally and the result says who ended it,
  when, why.
- A block is *stateful* when its class overrides :meth:`Block.update`; the master calls
  update only on those. A block with no feedthrough input that is stateful (an FMU plant, a
  unit delay, an integrator) breaks an algebraic loop.

So a sampled controller around a plant is the standard zero-order-hold co-simulation: at
t_k the plant's outputs (its state at t_k) are available, the controller evaluates its
command from them, then the plant integrates to t_{k+1} with that command held.

Under the Gauss-Seidel master (:mod:`cosim_formation.master.gauss_seidel`) the blocks are
instead stepped one after another in the diagram's order, ``update(t_k)`` then
``output(t_{k+1})`` for each, so an update may read inputs that changed since the block's
own ``output(t_k)``. The master says which promise holds in :attr:`Block.held_inputs`
(True under Jacobi): a block that reuses in ``update(t_k)`` what it read in
``output(t_k)`` must do so only when it is True.

Other forms
-----------
The class is the block's one definition: its ``output`` and ``update`` are the reference
(the plain path). What else a kind offers is declared here, typed, and found by these
methods, never by looking for attributes:

- :meth:`Block.core_form`: the kind's C core (the same file as its FMU's) with this
  block's parameter values; from it :meth:`Block.kernels` derives the compiled loop's
  kernel and :meth:`Block.fmu_form` the block's FMU instance;
- :meth:`Block.kernels`: the block's C forms for the compiled loop, when they are not a
  core (a linear map, an FMU's functions);
- :meth:`Block.fmu_form`: the block as FMU instances, when it is not a core (an FMU file,
  a Modelica model);
- :meth:`Block.details`: what a run's provenance records of the block (its seed).

State
-----
All state that :meth:`Block.update` changes lives in the block and is reachable through
:meth:`Block.get_state` (an independent snapshot) and :meth:`Block.set_state`.
:meth:`Block.initialize` sets the initial state for a run (it can be called again for a new
run); :meth:`Block.reset` returns the state to what it was right after the last
:meth:`Block.initialize`. Random generators belong to the state.

Errors
------
A block raises a :class:`~cosim_formation.errors.CosimError` subclass; the master stops the
run and raises a :class:`~cosim_formation.errors.SimulationError` that names the block, the
phase and the time, and carries the result recorded so far. :meth:`Block.terminate` must be
safe to call after a failed or partial :meth:`Block.initialize` and more than once.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from cosim_formation.errors import DiagramError
from cosim_formation.errors import EndRun as EndRun  # the protocol's request, re-exported
from cosim_formation.loop.kernels import Kernel, Slots, core_kernel
from cosim_formation.master.forms import CoreForm, FmuForm, core_fmu_form
from cosim_formation.policy import ExecutionPolicy

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

#: the unit string of a dimensionless signal
DIMENSIONLESS = "1"

#: the dtypes a port may have; "str" and "bytes" are held in numpy ``object`` arrays
DTYPES = ("float64", "float32", "int8", "uint8", "int16", "uint16", "int32", "uint32",
          "int64", "uint64", "bool", "str", "bytes")


def empty_signal(shape: tuple[int, ...], dtype: str) -> np.ndarray:
    """A zeroed array for a port of another dtype than float64 (``""`` / ``b""`` for text)."""
    if dtype in ("str", "bytes"):
        return np.full(shape, "" if dtype == "str" else b"", dtype=object)
    return np.zeros(shape, dtype=dtype)


@dataclass(frozen=True)
class Port:
    """A named input or output of a block.

    Parameters
    ----------
    name : str
        An identifier (letters, digits, ``_``), unique among the block's inputs and among its
        outputs.
    shape : tuple of int
        ``()`` for a scalar, ``(n,)`` for a vector, any numpy shape otherwise.
    unit : str or tuple of str or None
        SI unit string (``"m"``, ``"m/s"``, ``"rad"``, ``"N"``; ``"1"`` or ``""`` for
        dimensionless); for a 1-D port a tuple with one unit per element; ``None`` for a
        port that accepts or gives any unit (a generic delay, a channel), which the unit check
        skips.
    dtype : str
        One of :data:`DTYPES`; ``"float64"`` (the default) lives in the master's flat
        buffer and takes the fast paths.

    """

    name: str
    shape: tuple[int, ...] = ()
    unit: str | tuple[str, ...] | None = DIMENSIONLESS
    dtype: str = "float64"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise DiagramError(f"port name {self.name!r} is not an identifier")
        shape = tuple(int(n) for n in self.shape)
        if any(n < 1 for n in shape):
            raise DiagramError(f"port {self.name!r}: shape {shape} has an empty dimension")
        object.__setattr__(self, "shape", shape)
        if self.dtype not in DTYPES:
            raise DiagramError(f"port {self.name!r}: dtype {self.dtype!r}; expected one of "
                               f"{list(DTYPES)}")
        unit = self.unit
        if isinstance(unit, str):
            object.__setattr__(self, "unit", unit or DIMENSIONLESS)
        elif unit is not None:
            units = tuple(u or DIMENSIONLESS for u in unit)
            if len(shape) != 1 or len(units) != shape[0]:
                raise DiagramError(
                    f"port {self.name!r}: {len(units)} units given for shape {shape}; "
                    "a unit tuple needs a 1-D port with one unit per element"
                )
            object.__setattr__(self, "unit", units)

    @property
    def size(self) -> int:
        """Number of elements of the port."""
        return math.prod(self.shape)

    @property
    def float64(self) -> bool:
        """True for a float64 port (a slot of the master's flat buffer)."""
        return self.dtype == "float64"

    def element_units(self) -> tuple[str, ...] | None:
        """Return the unit of each element in C order, or None for a port of any unit."""
        if self.unit is None:
            return None
        if isinstance(self.unit, str):
            return (self.unit,) * self.size
        return self.unit


def _port_map(ports: Iterable[Port], block: str, kind: str) -> Mapping[str, Port]:
    result: dict[str, Port] = {}
    for port in ports:
        if not isinstance(port, Port):
            raise DiagramError(f"block {block!r}: {kind} {port!r} is not a Port")
        if port.name in result:
            raise DiagramError(f"block {block!r}: two {kind}s named {port.name!r}")
        result[port.name] = port
    return MappingProxyType(result)


class Block:
    """Base class of every block; see the module docstring for the protocol.

    Parameters
    ----------
    name : str
        Unique name of the block in its diagram (an identifier, no ``.``).
    inputs, outputs : sequence of Port
        The ports, in order.
    feedthrough : iterable of str
        Names of the inputs that :meth:`output` reads (direct feedthrough).
    period : int
        The block runs every ``period`` base steps (1: every step).

    """

    def __init__(
        self,
        name: str,
        *,
        inputs: Sequence[Port] = (),
        outputs: Sequence[Port] = (),
        feedthrough: Iterable[str] = (),
        period: int = 1,
    ) -> None:
        if not isinstance(name, str) or not _NAME.match(name):
            raise DiagramError(f"block name {name!r} is not an identifier")
        self.name = name
        self.inputs: Mapping[str, Port] = _port_map(inputs, name, "input")
        self.outputs: Mapping[str, Port] = _port_map(outputs, name, "output")
        feed = frozenset(feedthrough)
        unknown = sorted(feed - set(self.inputs))
        if unknown:
            raise DiagramError(
                f"block {name!r}: feedthrough names {unknown} that are not inputs "
                f"(inputs: {list(self.inputs)})"
            )
        self.feedthrough: frozenset[str] = feed
        if isinstance(period, bool) or not isinstance(period, int | np.integer) or period < 1:
            raise DiagramError(
                f"block {name!r}: period must be a whole number >= 1, got {period!r}"
            )
        self.period = int(period)
        #: True when no input changes between output(t_k) and update(t_k) (set by the master)
        self.held_inputs = True
        #: the execution policy of the run (set by the master; None: the environment's)
        self.policy: ExecutionPolicy | None = None
        self.u: Mapping[str, np.ndarray] = MappingProxyType({})
        self.y: Mapping[str, np.ndarray] = MappingProxyType({})
        self.t0 = 0.0

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

    @property
    def stateful(self) -> bool:
        """True when the class overrides :meth:`update`; the master then calls it."""
        return type(self).update is not Block.update

    @property
    def emits(self) -> bool:
        """True when the class overrides :meth:`output`; the master then calls it."""
        return type(self).output is not Block.output

    # --- wiring -----------------------------------------------------------------------
    def bind(self, inputs: Mapping[str, np.ndarray], outputs: Mapping[str, np.ndarray]) -> None:
        """Receive the views of the master's signal buffer, then call :meth:`on_bind`.

        Parameters
        ----------
        inputs : mapping of str to ndarray
            Read-only view of the source of each input, shape ``inputs[name].shape``.
        outputs : mapping of str to ndarray
            Writable view of each output slot, shape ``outputs[name].shape``.

        """
        self.u = MappingProxyType(dict(inputs))
        self.y = MappingProxyType(dict(outputs))
        self.on_bind()

    def on_bind(self) -> None:
        """Cache views of ``self.u`` / ``self.y`` for the hot loop (optional hook)."""

    # --- life cycle -------------------------------------------------------------------
    def start(self, t0: float) -> None:
        """Record the start time, then :meth:`initialize` (called by the master)."""
        self.t0 = float(t0)
        self.initialize(self.t0)

    def initialize(self, t0: float) -> None:
        """Set the initial state for a run that starts at ``t0`` (s). Inputs are not valid."""

    def output(self, t: float) -> None:
        """Write the outputs at time ``t`` (s) from the state and the feedthrough inputs."""

    def update(self, t: float, h: float) -> None:
        """Advance the state from ``t`` to ``t + h`` (s) with the inputs held at time ``t``."""
        raise NotImplementedError  # pragma: no cover - never called on stateless blocks

    def terminate(self) -> None:
        """Free what :meth:`initialize` acquired; safe after a failed start, idempotent."""

    # --- state ------------------------------------------------------------------------
    def get_state(self) -> Any:
        """Return an independent snapshot of the state (None for a stateless block)."""
        return None

    def set_state(self, state: Any) -> None:
        """Restore a snapshot taken by :meth:`get_state`."""
        if state is not None:
            raise NotImplementedError(f"block {self.name!r} has no state to set")

    def reset(self) -> None:
        """Return the state to what it was right after the last :meth:`initialize`."""
        self.initialize(self.t0)

    # --- other forms (see "Other forms" in the module docstring) ---------------------
    def core_form(self, *, step: float) -> CoreForm | None:
        """The kind's C core with this block's values, or None when the kind has none.

        Parameters
        ----------
        step : float
            The master's base step h, s.

        """
        return None

    def kernels(self, slots: Slots, *, step: float) -> Sequence[Kernel] | None:
        """The block's C forms for the compiled loop, or None (it is called from Python).

        Called after :meth:`initialize`. By default the kernel of :meth:`core_form`.

        Parameters
        ----------
        slots : Slots
            The buffer indices of the block's ports.
        step : float
            The master's base step h, s.

        """
        form = self.core_form(step=step)
        if form is None:
            return None
        return [core_kernel(self.name, form.spec, form.parameters,
                            inputs=list(self.inputs.values()),
                            outputs=list(self.outputs.values()), slots=slots,
                            update=form.update, prepare=form.prepare, finish=form.finish)]

    def fmu_form(self, *, step: float) -> FmuForm | None:
        """The block as FMU instances, or None when it has no FMU form.

        By default the one instance of :meth:`core_form`'s core.

        Parameters
        ----------
        step : float
            The base step h, s.

        """
        form = self.core_form(step=step)
        if form is None:
            return None
        return core_fmu_form(self.name, form, inputs=list(self.inputs.values()),
                             outputs=list(self.outputs.values()))

    def details(self) -> dict[str, Any]:
        """What a run's provenance records of this block besides its path (e.g. a seed)."""
        return {}


def _root(array: np.ndarray) -> np.ndarray:
    """The array that owns the memory of a view (follows ``.base``)."""
    while isinstance(array.base, np.ndarray):
        array = array.base
    return array


def stack_views(views: Sequence[np.ndarray], *, width: int | None = None) -> np.ndarray | None:
    """One ``(len(views), size)`` view over equally spaced slots of the same buffer.

    A block that serves many vehicles (the followers' controllers) reads (or writes) one
    array instead of a port per vehicle when the master laid the ports out at equal
    distances, which it does for the outputs of one block declared one after another (see
    "Signal storage"), and for the outputs of blocks of the same kind added one after
    another.

    Parameters
    ----------
    views : sequence of ndarray
        Views of the master's buffer (``self.u[...]`` or ``self.y[...]``), all of the same
        size, C-contiguous.
    width : int, optional
        Elements per row of the result (default: the size of a view); a row may span the
        slots that follow each view, up to the next view.

    Returns
    -------
    ndarray or None
        Shape ``(len(views), width)``, float64, sharing the memory (read-only when the first
        view is); None when the slots are not equally spaced in one buffer.

    """
    if not views:
        return None
    size = views[0].size
    root = _root(views[0])
    if any(v.size != size or not v.flags.c_contiguous or _root(v) is not root
           for v in views):
        return None
    addresses = [v.__array_interface__["data"][0] for v in views]
    width = size if width is None else int(width)
    stride = addresses[1] - addresses[0] if len(views) > 1 else 8 * width
    if stride < 8 * width or any(b - a != stride for a, b in itertools.pairwise(addresses)):
        return None
    start = addresses[0] - root.__array_interface__["data"][0]
    if start + stride * (len(views) - 1) + 8 * width > root.nbytes:
        return None
    stacked = np.ndarray((len(views), width), dtype=np.float64, buffer=root, offset=start,
                         strides=(stride, 8))
    if not views[0].flags.writeable:
        stacked.flags.writeable = False
    return stacked


class Gather:
    """Copy many equally sized input views into one ``(n, size)`` array, fast.

    When the views are already equally spaced in one buffer (:func:`stack_views`) the
    array *is* that view and :meth:`__call__` copies nothing; otherwise the views are
    grouped into runs that are, and each run is copied with one numpy assignment.

    Parameters
    ----------
    views : sequence of ndarray
        The input views, each of ``size`` elements.

    """

    def __init__(self, views: Sequence[np.ndarray]) -> None:
        views = list(views)
        size = views[0].size if views else 0
        whole = stack_views(views)
        self.copies: list[tuple[slice, np.ndarray]] = []
        if whole is not None:
            self.array = whole
            return
        self.array = np.empty((len(views), size))
        start = 0
        while start < len(views):
            stop = start + 1
            while stop < len(views) and stack_views(views[start:stop + 1]) is not None:
                stop += 1
            run = stack_views(views[start:stop])
            source = run if run is not None else views[start].reshape(1, size)
            self.copies.append((slice(start, stop), source))
            start = stop

    def __call__(self) -> np.ndarray:
        """Return the ``(n, size)`` array with the views' current values."""
        array = self.array
        for rows, source in self.copies:
            array[rows] = source
        return array
