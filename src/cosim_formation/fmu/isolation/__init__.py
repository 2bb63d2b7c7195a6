"""FMUs in a host process of their own: a crash, an exit or a hang costs the run, not us.

An isolated FMU is loaded through a *proxy FMU* (:func:`proxy_folder`): the same model
description, and a binary built by the package's toolchain whose FMI 2.0 / 3.0 functions
forward every call to a *host process* (``host.c``) that loads the FMU's own binary. fmpy
loads the proxy like any FMU, so the FMU block, the plain and the compiled loop (which
calls the FMI functions through their pointers), linearisation and ``fmu simulate`` work
unchanged. Calls cross a shared memory area, one round trip per step for a
Co-Simulation FMU (inputs, doStep and outputs together; ``channel.h``), values, FMU states
and log messages unchanged.

When the host dies (a signal, an exit) or does not answer a call within its time limit
(it is killed), the call returns ``fmi2Error`` / ``fmi3Error`` and every later call too;
:class:`Host` reads why, and the slave's error names the FMU, the FMI function, the
signal and the simulated time (:meth:`HostFailure.sentence`).

- :mod:`~cosim_formation.fmu.isolation.choice`: which FMUs are isolated (:func:`decide`);
- :mod:`~cosim_formation.fmu.isolation.build`: the host program and the proxy libraries;
- :mod:`~cosim_formation.fmu.isolation.folder`: the proxy FMU folder;
- :mod:`~cosim_formation.fmu.isolation.host`: the proxy's own functions, the failure.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from fmpy.model_description import ModelDescription

from cosim_formation.errors import CompileError
from cosim_formation.fmu.isolation.build import prepare
from cosim_formation.fmu.isolation.choice import CALL_TIMEOUT, MODES, decide, own, supported
from cosim_formation.fmu.isolation.folder import proxy_folder
from cosim_formation.fmu.isolation.host import Host, HostFailure
from cosim_formation.policy import default_policy, fallback

__all__ = ["CALL_TIMEOUT", "MODES", "Host", "HostFailure", "Isolation", "by_policy", "choose",
           "decide", "own", "prepare", "proxy_folder"]


@dataclass(frozen=True)
class Isolation:
    """An FMU instance run in a host process of its own.

    Attributes
    ----------
    fmu : str
        The FMU's file name, for messages.
    call_timeout : float
        The time limit of one FMI call, s: past it the host is killed and the call fails.

    """

    fmu: str
    call_timeout: float = CALL_TIMEOUT


def choose(md: ModelDescription, *, asked: str | None, rule: str
           ) -> tuple[bool, str, str | None]:
    """Whether an FMU runs in a host process here, why, and what prevents it.

    :func:`decide` gives the answer of the block's ``asked`` and the policy's ``rule``; an
    isolation this machine cannot give (not Linux, the host not built) turns it into
    ``False``, with that reason as both the reason and the third item (None otherwise).
    """
    isolated, reason = decide(md, asked=asked, rule=rule)
    unable = supported() if isolated else None
    if isolated and unable is None:
        try:
            prepare(md)
        except CompileError as exc:
            unable = f"the host process cannot be built here: {exc}"
    if unable is not None:
        return False, unable, unable
    return isolated, reason, None


def by_policy(md: ModelDescription, path: str | os.PathLike[str]) -> Isolation | None:
    """The isolation the environment's policy gives an FMU used outside a run (None: in process).

    For the FMUs that are loaded without a block: linearisation of a plant. An FMU that
    cannot be isolated here (not Linux, no compiler) runs in this process, said once on
    stderr.
    """
    run = default_policy()
    isolated, _, unable = choose(md, asked=None, rule=run.isolation)
    if unable is not None:
        fallback(f"FMUs run in this process: {unable}")
    if not isolated:
        return None
    return Isolation(fmu=Path(path).name, call_timeout=run.call_timeout)
