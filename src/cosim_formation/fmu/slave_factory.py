"""The slave of an FMU: the class for its FMI version and the interface asked for.

:mod:`cosim_formation.fmu.slave` holds the slave interface and the Co-Simulation slaves,
:mod:`cosim_formation.fmu.model_exchange` the Model Exchange slaves, which build on them;
the choice between the two lives here, above both. The Model Exchange module (and so
scipy) is imported only when a Model Exchange slave is made.
"""

from __future__ import annotations

from fmpy.model_description import ModelDescription

from cosim_formation.fmu.isolation import Isolation
from cosim_formation.fmu.log import FMULog
from cosim_formation.fmu.slave import Slave, Slave2, Slave3


def make_slave(*, block: str, description: ModelDescription, unzip_dir: str,
               log: FMULog | None = None, interface: str = "cs",
               solver: str = "LSODA", isolation: Isolation | None = None) -> Slave:
    """The slave for ``description`` and ``interface`` (``"cs"`` or ``"me"``).

    Co-Simulation: :class:`~cosim_formation.fmu.slave.Slave2` or ``Slave3``; Model Exchange:
    :class:`~cosim_formation.fmu.model_exchange.MESlave2` or ``MESlave3``, integrated with
    ``solver`` in this process. ``isolation``: the FMU runs in a host process of its own
    (:mod:`cosim_formation.fmu.isolation`; a Model Exchange FMU's calls each cross to it).
    """
    v3 = description.fmiVersion.startswith("3")
    if interface == "me":
        from cosim_formation.fmu.model_exchange import MESlave2, MESlave3

        me = MESlave3 if v3 else MESlave2
        return me(block=block, description=description, unzip_dir=unzip_dir, log=log,
                  solver=solver, isolation=isolation)
    cls = Slave3 if v3 else Slave2
    return cls(block=block, description=description, unzip_dir=unzip_dir, log=log,
               isolation=isolation)
