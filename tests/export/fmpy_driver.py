"""A minimal fmpy driver for the export tests: one Co-Simulation instance of an FMU."""

from __future__ import annotations

import shutil
import tempfile
from contextlib import contextmanager

import fmpy
from fmpy.fmi2 import FMU2Slave


@contextmanager
def cs_instance(path, *, name="instance", start=None, start_time=0.0, tolerance=None):
    """Yield an initialised FMU2Slave and a name -> value reference map; free it afterwards."""
    md = fmpy.read_model_description(str(path))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = tempfile.mkdtemp(prefix="fmu-")
    fmpy.extract(str(path), unzipdir)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=start_time, tolerance=tolerance)
        for key, value in (start or {}).items():
            fmu.setReal([refs[key]], [value])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        yield fmu, refs
        fmu.terminate()
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)


def get(fmu, refs, names):
    return fmu.getReal([refs[n] for n in names])


def set_inputs(fmu, refs, values):
    fmu.setReal([refs[n] for n in values], list(values.values()))
