"""Our master flies an SSP 1.0 package: its FMUs as blocks, its connections as wires.

:func:`read_ssp` reads ``SystemStructure.ssd`` with ``fmpy.ssp.ssd`` (checked against the
SSP 1.0 schema), its parameter sets and the annotations fmpy leaves aside: the step size
hint of each component (``osp:StepSizeHint``) and the base step of the default
experiment (``osp:FixedStepAlgorithm baseStepSize``; the smallest hint when absent).
:class:`SspSystem` then builds a :class:`~cosim_formation.master.Diagram`: one
:class:`~cosim_formation.fmu.FMUBlock` per component, named after it, with a scalar port
per connected input and per output (named after the variable), started with the values
of its parameter sets (unconnected inputs keep them), stepping every
``round(hint / base step)`` base steps; and a wire per connection. The master then steps
it like any diagram: outputs in feedthrough order at each communication point, FMUs
stepped together.

Only real connectors and one level of system (no sub-systems) are supported; anything
else is refused naming the element.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from cosim_formation.errors import SspError
from cosim_formation.fmu.ssd import SsdElement, read_system_structure
from cosim_formation.master import Diagram, Master, Recorder, Result
from cosim_formation.ssp.package import SSD_NAME
from cosim_formation.ssp.ssd import OSP_TYPE
from cosim_formation.ssp.ssd import qname as _q

#: relative tolerance of "a whole number of base steps"
WHOLE_STEPS = 1e-9


@dataclass(frozen=True)
class SspComponent:
    """A component of an SSP system.

    Attributes
    ----------
    name : str
    source : str
        The FMU's path inside the package.
    step_size_hint : float or None
        s.
    parameters : dict of str to str
        Start values from its parameter sets, as written (text).
    inputs, outputs : tuple of str
        Its connectors by kind.

    """

    name: str
    source: str
    step_size_hint: float | None
    parameters: dict[str, str] = field(default_factory=dict)
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()


@dataclass(frozen=True)
class SspSystem:
    """What an SSP package describes.

    Attributes
    ----------
    path : Path
        The ``.ssp`` file.
    name : str
    components : tuple of SspComponent
    connections : tuple of ((str, str), (str, str))
        (start component, connector) -> (end component, connector).
    base_step : float
        The master's base step, s.
    start_time, stop_time : float or None
        The default experiment, s.

    """

    path: Path
    name: str
    components: tuple[SspComponent, ...]
    connections: tuple[tuple[tuple[str, str], tuple[str, str]], ...]
    base_step: float
    start_time: float | None
    stop_time: float | None

    def period(self, component: SspComponent) -> int:
        """Base steps between two steps of ``component``.

        Raises
        ------
        SspError
            When its hint is not a whole number of base steps.

        """
        hint = component.step_size_hint
        if hint is None:
            return 1
        ratio = hint / self.base_step
        if round(ratio) < 1 or abs(ratio - round(ratio)) > WHOLE_STEPS * max(1.0, ratio):
            raise SspError(f"{self.path}: component {component.name!r}: step size hint "
                           f"{hint} s is not a whole number of base steps of "
                           f"{self.base_step} s")
        return round(ratio)

    def diagram(self, folder: str | os.PathLike[str]) -> Diagram:
        """Build the diagram, with the FMUs extracted into ``folder``.

        Raises
        ------
        SspError, FMUError, DiagramError
            A missing FMU, a parameter the FMU lacks, a wiring problem.

        """
        from cosim_formation.fmu import FMUBlock  # fmpy's FMU layer, only when flying
        from cosim_formation.fmu.description import port_name

        folder = Path(folder)
        with zipfile.ZipFile(self.path) as zf:
            names = set(zf.namelist())
            for comp in self.components:
                if comp.source not in names:
                    raise SspError(f"{self.path}: component {comp.name!r}: no file "
                                   f"{comp.source!r} in the package")
                zf.extract(comp.source, folder)
        wired = {end for _, end in self.connections}
        diagram = Diagram()
        for comp in self.components:
            inputs = [c for c in comp.inputs if (comp.name, c) in wired]
            diagram.add(FMUBlock(comp.name, folder / comp.source, inputs=inputs,
                                 start=comp.parameters, period=self.period(comp)))
        for (a, x), (b, u) in self.connections:
            diagram.connect(f"{a}.{port_name(x)}", f"{b}.{port_name(u)}")
        return diagram


def read_ssp(path: str | os.PathLike[str]) -> SspSystem:
    """Read an SSP 1.0 package.

    Raises
    ------
    SspError
        Not a zip with a valid ``SystemStructure.ssd``, a sub-system, a connector that is
        not real, a connection to or from the system's own connectors, or no base step.

    """
    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise SspError(f"{path}: not an SSP package (a zip file)")
    try:
        ssd = read_system_structure(str(path))
        with zipfile.ZipFile(path) as zf:
            root = ET.fromstring(zf.read(SSD_NAME))
    except (KeyError, OSError, ET.ParseError) as exc:
        raise SspError(f"{path}: cannot read {SSD_NAME}: {exc}") from exc
    except Exception as exc:  # fmpy raises a bare Exception for a schema violation
        raise SspError(f"{path}: {exc}") from exc
    hints = _step_size_hints(root)
    components = []
    for element in ssd.elements:
        if element.kind != "Component":
            raise SspError(f"{path}: element {element.name!r} is a "
                           f"{element.kind}; only FMU components are supported")
        components.append(_component(path, element, hints.get(element.name), root))
    connections = []
    for source, source_connector, end, end_connector in ssd.connections:
        if source is None or end is None:
            raise SspError(f"{path}: connection {source}.{source_connector} -> "
                           f"{end}.{end_connector} uses the system's connectors; "
                           "only connections between components are supported")
        connections.append(((source, source_connector), (end, end_connector)))
    start, stop, base = _experiment(root)
    if base is None:
        given = [h for h in hints.values() if h is not None]
        if not given:
            raise SspError(f"{path}: no base step: neither osp:FixedStepAlgorithm "
                           "baseStepSize nor any osp:StepSizeHint")
        base = min(given)
    return SspSystem(path=path, name=ssd.name, components=tuple(components),
                     connections=tuple(connections), base_step=base, start_time=start,
                     stop_time=stop)


def fly_ssp(path: str | os.PathLike[str], *, stop_time: float | None = None,
            signals: list[str] | None = None, every: int = 1) -> Result:
    """Fly an SSP package with our master from its start time.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` file.
    stop_time : float, optional
        s; the default experiment's stop time when omitted.
    signals : list of str, optional
        ``"component.port"`` outputs to record (every output by default).
    every : int
        Record every ``every`` base steps.

    Returns
    -------
    Result
        Columns ``component.port``, ``time`` in s.

    Raises
    ------
    SspError
        Without a stop time, or for an invalid package; SimulationError when a run fails.

    """
    system = read_ssp(path)
    stop = system.stop_time if stop_time is None else stop_time
    if stop is None:
        raise SspError(f"{system.path}: no stop time (give one; the default experiment "
                       "has none)")
    from cosim_formation.fmu import FMUBlock  # fmpy's FMU layer, only when flying

    folder = tempfile.mkdtemp(prefix="ssp-")
    try:
        diagram = system.diagram(folder)
        try:
            master = Master(diagram, step=system.base_step,
                            recorder=Recorder(signals, every=every))
            return master.run(stop, start_time=system.start_time or 0.0)
        finally:
            for block in diagram.blocks.values():  # every component is an FMU block
                if isinstance(block, FMUBlock):
                    block.close()
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _step_size_hints(root: ET.Element) -> dict[str, float | None]:
    hints: dict[str, float | None] = {}
    for comp in root.iter(_q("ssd", "Component")):
        hints[comp.get("name", "")] = None
        for annotation in comp.findall(f"{_q('ssd', 'Annotations')}/{_q('ssc', 'Annotation')}"):
            hint = annotation.find(_q("osp", "StepSizeHint"))
            if annotation.get("type") == OSP_TYPE and hint is not None:
                hints[comp.get("name", "")] = _positive(hint.get("value"), comp.get("name"))
    return hints


def _experiment(root: ET.Element) -> tuple[float | None, float | None, float | None]:
    ex = root.find(_q("ssd", "DefaultExperiment"))
    if ex is None:
        return None, None, None
    start_text, stop_text = ex.get("startTime"), ex.get("stopTime")
    start = float(start_text) if start_text is not None else None
    stop = float(stop_text) if stop_text is not None else None
    base = None
    for annotation in ex.iter(_q("ssc", "Annotation")):
        algorithm = annotation.find(f"{_q('osp', 'Algorithm')}/{_q('osp', 'FixedStepAlgorithm')}")
        if annotation.get("type") == OSP_TYPE and algorithm is not None:
            base = _positive(algorithm.get("baseStepSize"), "DefaultExperiment")
    return start, stop, base


def _positive(text: str | None, where: str | None) -> float:
    try:
        value = float(text or "")
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0.0):
        raise SspError(f"{where}: step size {text!r} is not a positive number of seconds")
    return value


def _component(path: Path, element: SsdElement, hint: float | None,
               root: ET.Element) -> SspComponent:
    for el in root.iter(_q("ssd", "Component")):
        if el.get("name") != element.name:
            continue
        for c in el.iter(_q("ssd", "Connector")):
            if c.find(_q("ssc", "Real")) is None and len(c):
                raise SspError(f"{path}: component {element.name!r}, connector "
                               f"{c.get('name')!r}: only real connectors are supported")
    return SspComponent(name=element.name, source=element.source, step_size_hint=hint,
                        parameters=dict(element.parameters), inputs=element.inputs,
                        outputs=element.outputs)
