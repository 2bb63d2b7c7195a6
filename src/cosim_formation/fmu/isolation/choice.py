"""Which FMUs run in a host process of their own: the per-FMU modes and the policy's rule.

An FMU block's ``isolation`` is ``"process"`` (a host process of its own), ``"none"``
(in this process) or None: then the execution policy's rule decides
(:data:`cosim_formation.policy.ISOLATIONS`): ``"foreign"`` (the default) isolates the
FMUs this package did not build and keeps its own in process; ``"all"`` and ``"none"``
say it for every FMU. The package's own FMUs say so in their model description: their
``generationTool`` starts with ``cosim-formation`` (the Modelica plants and the block
FMUs).
"""

from __future__ import annotations

import sys

from fmpy.model_description import ModelDescription

from cosim_formation.errors import FMUError
from cosim_formation.policy import CALL_TIMEOUT, call_timeout_problem

__all__ = ["CALL_TIMEOUT", "MODES", "OWN_TOOL", "check_mode", "check_timeout", "decide", "own",
           "supported"]

#: the isolation of one FMU: a host process of its own, or this process
MODES = ("process", "none")
#: how the package's own FMUs start their generationTool
OWN_TOOL = "cosim-formation"


def own(md: ModelDescription) -> bool:
    """True for an FMU this package built (its ``generationTool``)."""
    return (md.generationTool or "").strip().startswith(OWN_TOOL)


def check_mode(mode: str | None, *, where: str) -> None:
    """Refuse an isolation that is not one of :data:`MODES` (None: the policy decides)."""
    if mode is not None and mode not in MODES:
        raise FMUError(f"{where}: isolation {mode!r} is not one of {list(MODES)}")


def check_timeout(seconds: float | None, *, where: str) -> None:
    """Refuse a time limit that is not a number of seconds in (0, MAX_TIME]."""
    problem = None if seconds is None else call_timeout_problem(seconds)
    if problem is not None:
        raise FMUError(f"{where}: {problem}")


def decide(md: ModelDescription, *, asked: str | None, rule: str) -> tuple[bool, str]:
    """Whether the FMU runs in a host process, and why (the words of its provenance).

    Parameters
    ----------
    md : ModelDescription
        The FMU's model description.
    asked : {"process", "none"} or None
        The block's own isolation (None: the rule decides).
    rule : {"foreign", "all", "none"}
        The execution policy's rule.

    """
    if asked == "process":
        return True, "asked for (isolation = process)"
    if asked == "none":
        return False, "asked for (isolation = none)"
    if rule == "all":
        return True, "the policy isolates every FMU"
    if rule == "none":
        return False, "the policy isolates no FMU"
    if own(md):
        return False, f"built by {OWN_TOOL} (the policy isolates the other FMUs)"
    tool = (md.generationTool or "").strip() or "no generationTool"
    return True, f"not built by {OWN_TOOL} ({tool})"


def supported() -> str | None:
    """Why FMUs cannot be isolated on this machine (None: they can)."""
    if not sys.platform.startswith("linux"):
        return (f"isolated FMUs need Linux (shared memory and futexes between the "
                f"processes); this is {sys.platform}")
    return None
