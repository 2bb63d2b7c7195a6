"""How a run executes: the execution policy, its defaults, and what a run says it did.

One :class:`ExecutionPolicy` says which path computes a run, for the master
(:class:`~cosim_formation.master.Master` takes it), the command line (``--engine``) and
the results writer alike:

- ``engine``: ``"compiled"`` (the default) steps the diagram in the compiled step loop
  (:mod:`cosim_formation.loop`), each block on its C form (its C core, a linear map, its
  FMU's functions) and blocks without one called from Python in their place;
  ``"plain"`` steps every block's Python code in the master's own loop, the reference
  that the compiled loop is tested against;
- ``csv``: ``"c"`` writes 17-digit CSV with the C formatter, ``"numpy"`` with
  :func:`numpy.savetxt` (its reference);
- ``isolation``: which FMUs run in a host process of their own
  (:mod:`cosim_formation.fmu.isolation`) when their block does not say:
  ``"foreign"`` (the default) the FMUs this package did not build, ``"all"``, ``"none"``;
- ``call_timeout``: the time limit of one FMI call of an isolated FMU whose block gives
  none, s (default 60).

The environment gives the defaults, read here and nowhere else:
``COSIM_FORMATION_ENGINE=plain|compiled``, ``COSIM_FORMATION_CSV=c|numpy``,
``COSIM_FORMATION_ISOLATION=foreign|all|none``.

A path that is asked for and cannot run (a compiler missing, a Gauss-Seidel run, a
diagram that is mostly Python) falls back to the plain one: that is said once per process
on stderr (:func:`fallback`), and the run's provenance
(:data:`PROVENANCE_VERSION`, in ``summary.json``) states the path of every block and why
any fallback happened.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Mapping
from dataclasses import dataclass, replace

from cosim_formation.errors import CosimError

#: the engines, the default first
ENGINES = ("compiled", "plain")
#: the CSV formatters, the default first
CSV_FORMATTERS = ("c", "numpy")
#: the isolation rules, the default first
ISOLATIONS = ("foreign", "all", "none")
#: the default time limit of one FMI call of an isolated FMU, s
CALL_TIMEOUT = 60.0
#: the largest time limit of one FMI call, s
MAX_CALL_TIMEOUT = 1e7
#: the environment variables of the defaults
ENV = {"engine": "COSIM_FORMATION_ENGINE", "csv": "COSIM_FORMATION_CSV",
       "isolation": "COSIM_FORMATION_ISOLATION"}
#: the allowed values of each field given by name
_ALLOWED = {"engine": ENGINES, "csv": CSV_FORMATTERS, "isolation": ISOLATIONS}
#: the version of the ``provenance`` section of summary.json (docs/summary.md)
PROVENANCE_VERSION = 1


class PolicyError(CosimError, ValueError):
    """An execution policy with a value that is not one of those allowed."""


def call_timeout_problem(seconds: object) -> str | None:
    """What is wrong with a time limit of one FMI call, s (None: it is in (0, MAX])."""
    if isinstance(seconds, bool) or not isinstance(seconds, int | float) or \
            not 0.0 < seconds <= MAX_CALL_TIMEOUT:
        return f"call_timeout {seconds!r} must be above 0 and at most {MAX_CALL_TIMEOUT:g} s"
    return None


@dataclass(frozen=True)
class ExecutionPolicy:
    """Which path computes a run (see the module docstring).

    Parameters
    ----------
    engine : {"compiled", "plain"}
        The step loop.
    csv : {"c", "numpy"}
        The 17-digit CSV formatter.
    isolation : {"foreign", "all", "none"}
        Which FMUs whose block does not say run in a host process of their own.
    call_timeout : float
        The time limit of one FMI call of an isolated FMU whose block gives none, s.

    Raises
    ------
    PolicyError
        A value that is not allowed, naming the field and the values allowed.

    """

    engine: str = ENGINES[0]
    csv: str = CSV_FORMATTERS[0]
    isolation: str = ISOLATIONS[0]
    call_timeout: float = CALL_TIMEOUT

    def __post_init__(self) -> None:
        for name, allowed in _ALLOWED.items():
            value = getattr(self, name)
            if value not in allowed:
                raise PolicyError(f"execution policy: {name} {value!r} is not one of "
                                  f"{list(allowed)} (environment: {ENV[name]})")
        problem = call_timeout_problem(self.call_timeout)
        if problem is not None:
            raise PolicyError(f"execution policy: {problem}")

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None) -> ExecutionPolicy:
        """The defaults of the environment (:data:`ENV`); unset or empty: the default."""
        env = os.environ if environ is None else environ
        given = {name: env.get(var, "").strip().lower() for name, var in ENV.items()}
        default = cls()
        return cls(engine=given["engine"] or default.engine, csv=given["csv"] or default.csv,
                   isolation=given["isolation"] or default.isolation)

    def with_engine(self, engine: str | None) -> ExecutionPolicy:
        """The same policy with another engine (None: this one)."""
        return self if engine is None else replace(self, engine=engine)

    def with_isolation(self, isolation: str | None = None, *,
                       call_timeout: float | None = None) -> ExecutionPolicy:
        """The same policy with another isolation rule and default time limit (None: kept)."""
        return replace(self, isolation=self.isolation if isolation is None else isolation,
                       call_timeout=self.call_timeout if call_timeout is None
                       else call_timeout)


def default_policy() -> ExecutionPolicy:
    """The policy of the environment (:meth:`ExecutionPolicy.from_env`)."""
    return ExecutionPolicy.from_env()


_said: set[str] = set()
_lock = threading.Lock()


def fallback(message: str) -> bool:
    """Say on stderr, once per process and message, that a slower path ran instead.

    Returns True when the message was written now (False: said before).
    """
    with _lock:
        if message in _said:
            return False
        _said.add(message)
    with contextlib.suppress(OSError, ValueError):  # a closed stderr: provenance says it
        sys.stderr.write(f"cosim-formation: {message}\n")
    return True
