"""An fmpy driver for the block FMUs: one Co-Simulation instance, FMI 2.0 or 3.0."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager

import fmpy
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


class Instance:
    """An instantiated block FMU: reals and integers by name, the FMI version hidden."""

    def __init__(self, path, *, name: str = "block") -> None:
        self.md = fmpy.read_model_description(str(path))
        self.version = 3 if self.md.fmiVersion.startswith("3") else 2
        self.refs = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.unzipdir = tempfile.mkdtemp(prefix="block-fmu-")
        fmpy.extract(str(path), self.unzipdir)
        cls = FMU3Slave if self.version == 3 else FMU2Slave
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzipdir, instanceName=name,
                       modelIdentifier=self.md.coSimulation.modelIdentifier)
        self.fmu.instantiate()

    def set(self, values: Mapping[str, float | int]) -> None:
        """Set variables by name (integers for Integer / Int32 variables)."""
        reals = {n: v for n, v in values.items() if self.types[n] in ("Real", "Float64")}
        ints = {n: v for n, v in values.items() if n not in reals}
        if reals:
            refs = [self.refs[n] for n in reals]
            if self.version == 3:
                self.fmu.setFloat64(refs, [float(v) for v in reals.values()])
            else:
                self.fmu.setReal(refs, [float(v) for v in reals.values()])
        if ints:
            refs = [self.refs[n] for n in ints]
            if self.version == 3:
                self.fmu.setInt32(refs, [int(v) for v in ints.values()])
            else:
                self.fmu.setInteger(refs, [int(v) for v in ints.values()])

    def set_refs(self, refs: list[int], values: list[float]) -> None:
        if self.version == 3:
            self.fmu.setFloat64(refs, values)
        else:
            self.fmu.setReal(refs, values)

    def get_refs(self, refs: list[int]) -> list[float]:
        if self.version == 3:
            return self.fmu.getFloat64(refs)
        return self.fmu.getReal(refs)

    def initialize(self, *, start_time: float = 0.0,
                   values: Mapping[str, float | int] | None = None) -> None:
        """Set ``values`` and run the initialization mode."""
        if self.version == 3:
            self.set(values or {})
            self.fmu.enterInitializationMode(startTime=start_time)
        else:
            self.fmu.setupExperiment(startTime=start_time)
            self.set(values or {})
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def do_step(self, t: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self) -> None:
        try:
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.unzipdir, ignore_errors=True)


@contextmanager
def instance(path, *, name: str = "block") -> Iterator[Instance]:
    """Yield an instantiated :class:`Instance`; free it afterwards."""
    inst = Instance(path, name=name)
    try:
        yield inst
    finally:
        inst.close()
