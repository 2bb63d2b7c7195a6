"""The other forms of a block, declared by the block: its C core and its FMU instances.

A block kind defines its behaviour once, in its Python class (the reference, and the
plain path); a kind with a C core says so by :meth:`~cosim_formation.master.block.Block.
core_form`, which gives the core's configuration and this block's parameter values. From
that one declaration the rest is derived:

- the compiled loop's kernel (:func:`cosim_formation.loop.kernels.core_kernel`: the ports
  are the core's variables of the same names);
- the block as FMU instances (:class:`FmuForm`, :func:`core_fmu_form`), which a package of
  the whole diagram (:mod:`cosim_formation.ssp`) wires from the diagram's own connections.

A block without a core (an FMU, a controller whose FMU is a Modelica model) gives its
:class:`FmuForm` itself.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from cosim_formation.loop.kernels import CoreHandle, PortLike, variable_names
from cosim_formation.native.core import CoreSpec

#: (component, variable) of an FMU instance
Element = tuple[str, str]


@dataclass(frozen=True)
class CoreForm:
    """A block's C core, configured, with this block's values.

    Attributes
    ----------
    spec : CoreSpec
        The configuration (its variables' start values are the kind's defaults).
    parameters : mapping of str to float or int
        This block's values of parameters (and of inputs it leaves unconnected).
    update : bool
        The core advances in the update phase (it has state, or it follows the time).
    prepare, finish : callable, optional
        Hooks of the compiled loop on the core's instance (see
        :class:`~cosim_formation.loop.kernels.CoreKernel`).

    """

    spec: CoreSpec
    parameters: Mapping[str, float | int]
    update: bool = True
    prepare: Callable[[CoreHandle], None] | None = None
    finish: Callable[[CoreHandle], None] | None = None


@dataclass(frozen=True)
class ModelicaModel:
    """An FMU a package builds from a model of the package's Modelica library."""

    name: str


#: what an FMU instance is made from: a core (built into a block FMU), an FMU file, or a
#: Modelica model of the package's library
FmuSource = CoreSpec | Path | ModelicaModel


@dataclass(frozen=True)
class FmuComponent:
    """One FMU instance of a block's form.

    Attributes
    ----------
    name : str
        Instance name, unique in the package.
    source : CoreSpec or Path or ModelicaModel
        What the FMU is made from.
    parameters : mapping of str to float or int
        Start values of the instance (its parameters, unconnected inputs).

    """

    name: str
    source: FmuSource
    parameters: Mapping[str, float | int] = field(default_factory=dict)


@dataclass(frozen=True)
class Alias:
    """An output element that is the value of one of the block's input elements."""

    port: str
    index: int


@dataclass(frozen=True)
class FmuForm:
    """A block as FMU instances, with where each of its port elements is.

    Attributes
    ----------
    components : tuple of FmuComponent
        The instances.
    inputs : mapping of str to tuple of tuple of Element
        Each input port: per element (C order), the instance inputs it feeds.
    outputs : mapping of str to tuple of (Element or Alias)
        Each output port: per element, the instance output that gives it, or the input
        element it repeats.
    connections : tuple of (Element, Element)
        Wires inside the form, (output, input).

    """

    components: tuple[FmuComponent, ...]
    inputs: Mapping[str, tuple[tuple[Element, ...], ...]]
    outputs: Mapping[str, tuple[Element | Alias, ...]]
    connections: tuple[tuple[Element, Element], ...] = ()


def core_fmu_form(name: str, form: CoreForm, *, inputs: Sequence[PortLike],
                  outputs: Sequence[PortLike]) -> FmuForm:
    """The FMU form of block ``name`` with a core: one instance, ports = variables by name."""
    return FmuForm(
        components=(FmuComponent(name, form.spec, dict(form.parameters)),),
        inputs={p.name: tuple(((name, v),) for v in variable_names(p)) for p in inputs},
        outputs={p.name: tuple((name, v) for v in variable_names(p)) for p in outputs})
