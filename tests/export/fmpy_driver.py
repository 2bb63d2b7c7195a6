"""A minimal fmpy driver for the export tests: one Co-Simulation instance of an FMU."""

from __future__ import annotations

import shutil
import tempfile
from contextlib import contextmanager

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave
from plant_equations import INPUTS, STATES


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


def input_table(times, inputs):
    """fmpy's input table: ``time`` and one column per plant input (inputs: (n, 7))."""
    rows = np.zeros(len(times), dtype=[("time", float)] + [(n, float) for n in INPUTS])
    rows["time"] = times
    for i, name in enumerate(INPUTS):
        rows[name] = inputs[:, i]
    return rows


def held_input_table(times, inputs):
    """Each value held until the next point: a step at every point (fmpy's input events)."""
    return input_table(np.repeat(times, 2)[1:], np.repeat(inputs, 2, axis=0)[:-1])


def states_at(result, times):
    """The 12 states of an fmpy result at ``times`` (first row of each time), (n, 12)."""
    _, first = np.unique(result["time"], return_index=True)
    rows = result[first]
    np.testing.assert_allclose(rows["time"], times, atol=1e-9)
    return np.column_stack([rows[name] for name in STATES])
