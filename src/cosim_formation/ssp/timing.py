"""The package's timing, said once: base step, step size hints and feedthrough depth.

An SSP master such as ECOS passes values only between steps: at every base step it steps
the components due, then copies every connection's value once, then sets every
component's inputs and reads its outputs again. So a value moves one connection per base
step, and a chain of FMUs with direct feedthrough (outputs that depend on the inputs of
the same instant: a controller, a disturbance, the mixer, the prediction block) needs one
base step per FMU to carry the plants' new state through to the plants' inputs. Our
master (the reference) evaluates such chains at once, in feedthrough order.

The rule (docs/ssp-timing.md):

- every component's step size hint is the scenario's step h: all FMUs step together,
  over [t_k, t_k+1] with the inputs of t_k, and their clocks agree (a time-dependent FMU
  such as a disturbance answers at t_k+1 when it is read after that step);
- each component's *feedthrough depth* is 0 when no output depends directly on an input
  (plants, channel, integrators, sources), else 1 + the largest depth of the components
  feeding it; a cycle of feedthrough components (an algebraic loop) is refused;
- after the step at base step 0, an output of depth d is right from the d-th base step
  on, and reaches a component fed by it one base step later; so the base step is h / n
  with n the larger of 1 + the largest depth of a component that feeds one without
  feedthrough (the plants get their inputs before they step again at base step n) and
  the largest depth (every output is right at t_k+1, n base steps on, where it is read).

With that, ECOS's exchange gives, at every t_k, our master's Jacobi values.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

from cosim_formation.errors import SspError


def has_feedthrough(fmu: str | Path) -> bool:
    """Whether some output of the FMU depends directly on one of its inputs.

    Reads ``ModelStructure``: an output whose dependencies are not listed depends on
    every input (FMI 2.0 and 3.0).
    """
    from cosim_formation.fmu.description import load_description

    description = load_description(str(fmu))
    inputs = {v.name for v in description.modelVariables if v.causality == "input"}
    if not inputs:
        return False
    return any(unknown.dependencies is None or inputs & {d.name for d in unknown.dependencies}
               for unknown in description.outputs)


def feedthrough_depths(feedthrough: Mapping[str, bool],
                       connections: Iterable[tuple[str, str]]) -> dict[str, int]:
    """The feedthrough depth of each component.

    Parameters
    ----------
    feedthrough : mapping of str to bool
        Component -> whether it has direct feedthrough.
    connections : iterable of (str, str)
        (source component, sink component) of every connection.

    Returns
    -------
    dict of str to int
        0 for a component without feedthrough, else 1 + the largest depth of the
        components that feed it.

    Raises
    ------
    SspError
        When components with feedthrough form a cycle (an algebraic loop), naming them.

    """
    feeders: dict[str, set[str]] = {c: set() for c in feedthrough}
    for source, sink in connections:
        feeders.setdefault(sink, set()).add(source)
    depths: dict[str, int] = {}

    def depth(c: str, path: tuple[str, ...]) -> int:
        if c in depths:
            return depths[c]
        if not feedthrough.get(c, False):
            depths[c] = 0
            return 0
        if c in path:
            loop = (*path[path.index(c):], c)
            raise SspError("an algebraic loop of components with direct feedthrough: "
                           + " -> ".join(reversed(loop)))
        depths[c] = 1 + max((depth(s, (*path, c)) for s in feeders.get(c, ())), default=0)
        return depths[c]

    for c in feedthrough:
        depth(c, ())
    return depths


def sub_steps(depths: Mapping[str, int], connections: Iterable[tuple[str, str]]) -> int:
    """Base steps per step h.

    The larger of 1 + the largest depth of a component that feeds a component without
    feedthrough (which steps with the inputs it has then) and the largest depth (whose
    outputs are read at t_k+1); at least 1.
    """
    feeding = [depths.get(source, 0) + 1 for source, sink in connections
               if depths.get(sink, 0) == 0]
    return max([1, *feeding, *depths.values()])
