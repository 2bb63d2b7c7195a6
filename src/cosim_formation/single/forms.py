"""The whole scenario in C forms: derived from the built Diagram, block by block.

:func:`scenario_form` lays the diagram out as our master does (a
:class:`~cosim_formation.master.Master` of the flight: its block order, which is the
feedthrough order, and its signal buffer) and asks every block for its C form, as the
compiled loop does, through the blocks' hooks:

- a block with a C core (:meth:`~cosim_formation.master.block.Block.core_form`): an
  instance of the core's configuration, its ports mapped to the core's variables
  (:func:`~cosim_formation.loop.kernels.core_kernel`), its values set before it starts;
- a block whose C form is a linear map (:meth:`~cosim_formation.master.block.Block.
  kernels`, the controllers): the map's rows and state, its coefficients made of its named
  gains;
- a plant (an FMU block whose FMU this exporter built from the Modelica library): the
  model's generated code behind the block-core ABI, its ports mapped to the FMU's
  variables by the block's own :meth:`~cosim_formation.master.block.Block.fmu_form`.

Anything else is refused naming the block and why. Each distinct core configuration and
each plant model is one *unit* (one translation unit, its symbols renamed by a prefix).
The parameters of the FMU are the values that do not fix the structure: every core
parameter its configuration does not list as fixed (:attr:`~cosim_formation.native.core.
CoreSpec.fixed`: the time grid, the delays that size the channel's rings), every
parameter of a plant model and its integrator tolerance, every gain of a linear map;
each is named ``block.variable`` and defaults to the scenario's value. The fixed values
and the topology are written into the FMU's description.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cosim_formation.errors import ExportError
from cosim_formation.loop.kernels import LinearKernel, Slots, core_kernel, variable_names
from cosim_formation.master import Block, Master
from cosim_formation.native.core import CoreSpec

if TYPE_CHECKING:
    from cosim_formation.export.frontend import FlatModel
    from cosim_formation.scenario.builder import Flight

#: the library's model of a plant FMU (with the FMU's defaults), or None: not ours
PlantModels = Callable[[Path], "FlatModel | None"]


@dataclass(frozen=True)
class Unit:
    """One translation unit of the FMU: a core's configuration, or a plant model.

    Attributes
    ----------
    spec : CoreSpec or None
        The core's configuration.
    model : FlatModel or None
        The plant model (with the library's defaults), whose code is generated.

    """

    spec: CoreSpec | None = None
    model: Any = None


@dataclass
class CoreUse:
    """An instance of a unit: a block with a core, or a plant.

    Attributes
    ----------
    block : str
    unit : int
        Index into :attr:`ScenarioForm.units`.
    feedthrough : bool
        Evaluate the outputs of the inputs of the same step.
    update : bool
        It advances in the update phase.
    in_buf, in_vr, out_buf, out_vr : list of int
        Buffer index and Real value reference of each input and output element.
    reals, integers : list of (int, float or int)
        (value reference, value) set before it starts.

    """

    block: str
    unit: int
    feedthrough: bool
    update: bool
    in_buf: list[int]
    in_vr: list[int]
    out_buf: list[int]
    out_vr: list[int]
    reals: list[tuple[int, float]] = field(default_factory=list)
    integers: list[tuple[int, int]] = field(default_factory=list)


@dataclass
class LinearUse:
    """A block's linear map and the gains its coefficients are made of.

    Attributes
    ----------
    block : str
    kernel : LinearKernel
        The map (rows over buffer indices, the state as it starts).
    gains : list of str
        The gains the coefficients use, in index order.
    state : list of float
        The state when a run starts.

    """

    block: str
    kernel: LinearKernel
    gains: list[str]
    state: list[float]


@dataclass(frozen=True)
class Parameter:
    """A parameter of the FMU.

    Attributes
    ----------
    name : str
        ``block.variable``.
    kind : {"Real", "Integer"}
    value : float or int
        The scenario's value (the FMU's default).
    unit : str or None
    description : str
    target : (str, int, int)
        ``("core", instance, value reference)`` (an Integer: ``("integer", ...)``) or
        ``("gain", linear map, gain index)``.

    """

    name: str
    kind: str
    value: float | int
    unit: str | None
    description: str
    target: tuple[str, int, int]


@dataclass(frozen=True)
class Signal:
    """A recorded signal, an output of the FMU: ``vehicle.signal`` at a buffer entry."""

    name: str
    buffer: int
    unit: str | None
    description: str


@dataclass
class ScenarioForm:
    """Everything the FMU's C is generated from.

    Attributes
    ----------
    step : float
        The base step h, s.
    units : list of Unit
    cores : list of CoreUse
    linears : list of LinearUse
    out_ops, upd_ops : list of (str, int, int)
        The ops of the output and update phases in the master's order: (``"core"`` or
        ``"linear"``, index, period in steps).
    buffer_names : list of str
        ``block.port[e]`` of every buffer entry.
    signals : list of Signal
    parameters : list of Parameter
    fixed : list of (str, float or int)
        The values fixed at export (``block.variable``).

    """

    step: float
    units: list[Unit] = field(default_factory=list)
    cores: list[CoreUse] = field(default_factory=list)
    linears: list[LinearUse] = field(default_factory=list)
    out_ops: list[tuple[str, int, int]] = field(default_factory=list)
    upd_ops: list[tuple[str, int, int]] = field(default_factory=list)
    buffer_names: list[str] = field(default_factory=list)
    signals: list[Signal] = field(default_factory=list)
    parameters: list[Parameter] = field(default_factory=list)
    fixed: list[tuple[str, float | int]] = field(default_factory=list)

    def values(self) -> dict[str, float | int]:
        """Every parameter's value by name."""
        return {p.name: p.value for p in self.parameters}


def scenario_form(flight: Flight, *, step: float, plants: PlantModels,
                  recorded: Sequence[str] | None = None) -> ScenarioForm:
    """The C forms of a built flight's diagram (see the module docstring).

    Parameters
    ----------
    flight : Flight
        The built scenario.
    step : float
        The base step h, s.
    plants : callable
        ``plants(fmu)`` -> the library's model of a plant FMU, or None.
    recorded : sequence of str, optional
        The signals the scenario records (``[simulation] record``), which become the
        outputs with every vehicle's position; every signal when None.

    Raises
    ------
    ExportError
        A block without a C form, a plant FMU that is not one of the library's models, a
        linear map whose gains do not make its coefficients, two variables of one name.

    """
    master = Master(flight.diagram, step=step)
    form = ScenarioForm(step=step)
    units: dict[object, int] = {}
    for block in master.blocks:
        for port in block.outputs.values():
            form.buffer_names += [f"{block.name}.{n}" for n in variable_names(port)]
        slots = Slots(master.slots, block.name)
        core = block.core_form(step=step)
        if core is not None:
            _core(form, units, block, core, slots, step)
            continue
        from cosim_formation.fmu import FMUBlock  # fmpy's layer, loaded with the plants

        if isinstance(block, FMUBlock):
            _plant(form, units, block, slots, step, plants)
            continue
        _linear(form, block, slots, step)
    if len(form.buffer_names) != master.buffer.size:  # pragma: no cover - the layout
        raise ExportError("scenario FMU: the buffer names do not follow the master's layout")
    _signals(form, flight, master, recorded)
    names = [p.name for p in form.parameters] + [s.name for s in form.signals]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ExportError(f"scenario FMU: two variables named {twice[:5]} (a vehicle named "
                          "like a block?)")
    return form


def _unit(form: ScenarioForm, units: dict[object, int], key: object, unit: Unit) -> int:
    if key not in units:
        units[key] = len(form.units)
        form.units.append(unit)
    return units[key]


def _ops(form: ScenarioForm, kind: str, index: int, period: int, update: bool) -> None:
    form.out_ops.append((kind, index, period))
    if update:
        form.upd_ops.append((kind, index, period))


def _core(form: ScenarioForm, units: dict[object, int], block: Block, core: Any,
          slots: Slots, step: float) -> None:
    from cosim_formation.loop.library import unit_key

    spec: CoreSpec = core.spec
    kernel = core_kernel(block.name, spec, core.parameters, inputs=list(block.inputs.values()),
                         outputs=list(block.outputs.values()), slots=slots,
                         update=core.update)
    unit = _unit(form, units, unit_key(spec), Unit(spec=spec))
    index = len(form.cores)
    use = CoreUse(block=block.name, unit=unit, feedthrough=spec.feedthrough,
                  update=core.update, in_buf=kernel.in_buf, in_vr=kernel.in_vr,
                  out_buf=kernel.out_buf, out_vr=kernel.out_vr)
    variables = spec.by_name()
    for name, value in core.parameters.items():
        v = variables[name]
        if v.kind == "Real":
            use.reals.append((v.reference, float(value)))
        else:
            use.integers.append((v.reference, int(value)))
    form.cores.append(use)
    given = dict(core.parameters)
    for v in spec.variables:
        if v.causality != "parameter":
            continue
        value = given.get(v.name, v.start if v.start is not None else 0)
        full = f"{block.name}.{v.name}"
        if v.name in spec.fixed:
            form.fixed.append((full, value))
            continue
        kind = "core" if v.kind == "Real" else "integer"
        form.parameters.append(Parameter(
            name=full, kind=v.kind, value=float(value) if v.kind == "Real" else int(value),
            unit=v.unit, description=f"{block.name}: {v.description}" if v.description
            else block.name, target=(kind, index, v.reference)))
    _ops(form, "core", index, block.period, core.update)


def _plant(form: ScenarioForm, units: dict[object, int], block: Any, slots: Slots,
           step: float, plants: PlantModels) -> None:
    from cosim_formation.export.codegen import DEFAULT_TOLERANCE, variable_names

    fmu = block.fmu_form(step=step)
    if fmu is None or len(fmu.components) != 1:
        raise ExportError(f"block {block.name!r}: its FMU has array variables; the scenario "
                          "FMU carries plants of scalar variables")
    component = fmu.components[0]
    model = plants(Path(component.source))
    if model is None:
        raise ExportError(f"block {block.name!r}: {Path(component.source).name} is not an FMU "
                          "this exporter built from its Modelica library, so its model code "
                          "cannot be compiled into the scenario FMU")
    names = variable_names(model)
    vr = {n: i for i, n in enumerate(names)}
    # (buffer index, value reference) of each input sink and each output element
    ins = [(index, vr[variable]) for port, elements in fmu.inputs.items()
           for index, sinks in zip(slots(port), elements, strict=True) for _, variable in sinks]
    outs = [(index, vr[variable]) for port, sources in fmu.outputs.items()
            for index, (_, variable) in zip(slots(port), sources, strict=True)]
    unit = _unit(form, units, ("plant", model.name), Unit(model=model))
    index = len(form.cores)
    use = CoreUse(block=block.name, unit=unit, feedthrough=bool(block.feedthrough),
                  update=True, in_buf=[i for i, _ in ins], in_vr=[v for _, v in ins],
                  out_buf=[i for i, _ in outs], out_vr=[v for _, v in outs])
    given = dict(component.parameters)
    parameters = {p.name: p for p in model.parameters}
    tolerance = block.tolerance if block.tolerance is not None else DEFAULT_TOLERANCE
    for name, value in given.items():
        if name not in parameters:  # an input's or a state's start value: fixed
            use.reals.append((vr[name], float(value)))
    form.cores.append(use)
    for p in model.parameters:
        form.parameters.append(Parameter(
            name=f"{block.name}.{p.name}", kind="Real", value=float(given.get(p.name, p.value)),
            unit=p.unit or None, description=f"{block.name}: {p.description or p.name}",
            target=("core", index, vr[p.name])))
    form.parameters.append(Parameter(
        name=f"{block.name}.tolerance", kind="Real", value=float(tolerance), unit=None,
        description=f"{block.name}: relative and absolute tolerance of the plant's "
        "Dormand-Prince 5(4) integrator", target=("core", index, vr["tolerance"])))
    _ops(form, "core", index, block.period, True)


def _linear(form: ScenarioForm, block: Block, slots: Slots, step: float) -> None:
    block.initialize(0.0)  # the kernels of a block as a run starts
    try:
        made = block.kernels(slots, step=step)
    finally:
        block.terminate()
    if made is None or not made or not all(isinstance(k, LinearKernel) for k in made):
        raise ExportError(f"block {block.name!r} ({type(block).__name__}) has no C form (no "
                          "core, no linear map, not a plant of the library), so the "
                          "scenario FMU cannot carry it")
    for kernel in made:
        assert isinstance(kernel, LinearKernel)
        index = len(form.linears)
        gains = _check_gains(block.name, kernel)
        state = [] if kernel.state is None else [float(x) for x in kernel.state.ravel()]
        form.linears.append(LinearUse(block=block.name, kernel=kernel, gains=gains,
                                      state=state))
        for g, name in enumerate(gains):
            form.parameters.append(Parameter(
                name=f"{block.name}.{name}", kind="Real", value=float(kernel.gains[name]),
                unit=None, description=f"{block.name}: gain {name}",
                target=("gain", index, g)))
        _ops(form, "linear", index, block.period, kernel.state is not None)


def _check_gains(block: str, kernel: LinearKernel) -> list[str]:
    """The gains the coefficients use; each coefficient must be what its gains make."""
    if not kernel.y_gains:
        return []
    gains: dict[str, None] = {}
    for row, made in zip(kernel.y_rows, kernel.y_gains, strict=True):
        for (coefficient, _), combination in zip(row, made, strict=True):
            if not combination:
                continue
            s = combination[0][0] * kernel.gains[combination[0][1]]
            for factor, name in combination[1:]:
                s += factor * kernel.gains[name]
            if s != coefficient:
                raise ExportError(f"block {block!r}: a coefficient {coefficient!r} of its "
                                  f"linear map is not what its gains make ({s!r})")
            gains.update((name, None) for _, name in combination)
    return list(gains)


def _signals(form: ScenarioForm, flight: Flight, master: Master,
             recorded: Sequence[str] | None) -> None:
    blocks = {b.name: b for b in master.blocks}
    for name, (port, element) in flight.signals.items():
        vehicle, _, signal = name.partition(".")
        if recorded is not None and name not in recorded and signal not in ("x", "y", "z"):
            continue
        block, _, port_name = port.partition(".")
        offset, _ = master.slots[port]
        units = blocks[block].outputs[port_name].element_units()
        e = element or 0
        form.signals.append(Signal(name=name, buffer=offset + e,
                                   unit=None if units is None else units[e],
                                   description=f"{signal} of {vehicle} ({port}"
                                   f"{'' if element is None else f'[{e + 1}]'})"))
