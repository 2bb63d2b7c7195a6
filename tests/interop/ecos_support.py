"""Import ECOS (PyPI ``ecospy``) with the TBB library it needs loaded first.

ecospy's engine links ``libtbb.so.12``. Debian's ``libtbb12`` puts it on the loader's
path; the PyPI package ``tbb`` puts it in the environment's ``lib/`` folder, which the
loader does not search, so it is loaded here with ``RTLD_GLOBAL`` before ecospy is.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys
from pathlib import Path
from types import ModuleType

TBB = "libtbb.so.12"


def preload_tbb() -> None:
    """Load libtbb.so.12 from the environment's lib/ folder, if it is there."""
    for folder in (Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"):
        if (folder / TBB).is_file():
            ctypes.CDLL(str(folder / TBB), mode=ctypes.RTLD_GLOBAL)
            return


def import_ecospy() -> ModuleType:
    """Return the ecospy module, with TBB preloaded; skip the test where it is missing.

    ecospy and tbb publish wheels for some Python versions only (pyproject.toml installs
    them where they exist): without them the ECOS tests are skipped with the reason.
    """
    import pytest

    version = f"{sys.version_info[0]}.{sys.version_info[1]}"
    try:
        preload_tbb()
        import ecospy
    except (ImportError, OSError) as exc:
        pytest.skip(f"ECOS (ecospy + tbb) is not available for Python {version}: {exc}")
    return ecospy


def run_ecos(models, *, parameters, inputs, step, n_steps, outputs,
             parameter_set="initialValues"):
    """Step an ECOS simulation and sample its outputs at every communication point.

    Parameters
    ----------
    models : dict of str to Path
        Instance name -> FMU, or ``{"ssp": path}`` for an SSP package.
    parameters : dict of str to float
        ``"instance::variable"`` -> start value.
    inputs : callable or None
        ``inputs(t)`` -> dict ``"instance::variable"`` -> value, set before the step from t.
    step : float
        Communication step, s.
    n_steps : int
        Number of steps.
    outputs : list of str
        ``"instance::variable"`` names to sample.
    parameter_set : str or None
        For an SSP package: the parameter set ECOS applies (None: none, every FMU on
        its own defaults).

    Returns
    -------
    ndarray, shape (n_steps + 1, len(outputs))
        The outputs at t_k = k * step.

    """
    import numpy as np

    ecos = import_ecospy()
    structure = None
    if "ssp" in models:
        simulation = ecos.EcosSimulation(ssp_path=str(models["ssp"]), step_size=step)
        init = {} if parameter_set is None else {"parameter_set": parameter_set}
    else:
        structure = ecos.EcosSimulationStructure()
        for name, path in models.items():
            structure.add_model(name, str(path))
        structure.add_parameter_set("start", dict(parameters))
        simulation = ecos.EcosSimulation(structure=structure, step_size=step)
        init = {"parameter_set": "start"}
    rows = np.empty((n_steps + 1, len(outputs)))
    try:
        simulation.init(**init)
        for k in range(n_steps + 1):
            t = k * step
            if inputs is not None:
                for name, value in inputs(t).items():
                    simulation.set_real(name, float(value))
            rows[k] = [simulation.get_real(name) for name in outputs]
            if k < n_steps:
                simulation.step()
        simulation.terminate()
    finally:
        simulation.free()
        if structure is not None:
            structure.free()
    return rows
