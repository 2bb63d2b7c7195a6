"""What of a scenario an SSP package of the formation can carry, and what it refuses.

SSP 1.0 describes FMUs and the connections between them; it has no transport delay, no
packet loss and no timed event. The package of :mod:`cosim_formation.ssp.system` holds the
plants, the controllers and, per follower, a link FMU that delivers the leader's state one
step late (the channel's smallest delay). A co-simulation of it equals our master's flight
of the scenario only when the scenario has none of the following, each refused naming its
key:

- a command that varies in time (only ``step`` terms from t = 0 without ``duration``);
- ``formation.switches`` (a geometry switch is a timed event);
- ``disturbances.input`` / ``disturbances.output``;
- a follower without a direct link from the leader (relayed data);
- on a link from the leader: a delay of more than one step, ``down`` windows, ``loss``
  or a ``rate`` below one sample per step;
- ``vehicles[i].tolerance`` (SSP cannot pass an integrator tolerance to the FMU's setup);
- a block kind registered in :mod:`cosim_formation.scenario.kinds` that the package does
  not carry (each kind says what of it the SSP cannot reproduce);
- delay compensation (``design.compensation``, ``vehicles[i].compensation`` other than
  ``"none"``): the package's followers take the leader's data as the link FMU holds it;
  it has no block that predicts the leader over the data's age (and no time stamps to
  take the age from), and its links carry one step of delay only;
- ``simulation.algorithm = "gauss-seidel"`` (an SSP master such as ECOS exchanges values
  only between steps, as our Jacobi master does).

Links that do not start at the leader are accepted and left out: a follower's controller
uses only the leader's data, and a relayed sample of it (at least two steps old) is never
newer than the direct one-step sample, so those links change nothing in the flight.
"""

from __future__ import annotations

from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import schema
from cosim_formation.scenario.kinds import KINDS
from cosim_formation.scenario.loader import LoadedScenario

#: relative tolerance of "at most one step"
WHOLE_STEPS = 1e-9


def ssp_problems(scenario: schema.Scenario) -> list[str]:
    """Every feature of ``scenario`` an SSP package cannot reproduce, one line each.

    Returns
    -------
    list of str
        ``"key: what it is; what the SSP allows"`` lines, empty when the scenario fits.

    """
    return [*_command_problems(scenario), *_formation_problems(scenario),
            *_kind_problems(scenario), *_link_problems(scenario),
            *_compensation_problems(scenario), *_algorithm_problems(scenario)]


def _kind_problems(sc: schema.Scenario) -> list[str]:
    """What each registered block kind says the SSP cannot carry of it."""
    problems = []
    for kind in KINDS:
        if kind.ssp_problems is None:
            problems.append(f"every vehicle has a {kind.name!r} block; the SSP package "
                            "carries none")
        else:
            problems += kind.ssp_problems(sc)
    return problems


def check_expressible(loaded: LoadedScenario) -> None:
    """Raise when the scenario has a feature an SSP package cannot reproduce.

    Raises
    ------
    ScenarioError
        Listing every such feature with its key.

    """
    problems = ssp_problems(loaded.scenario)
    if problems:
        raise ScenarioError(f"{loaded.path}: an SSP package cannot reproduce this scenario:\n"
                            + "\n".join(f"  {p}" for p in problems))


def constant_command(scenario: schema.Scenario) -> tuple[float, float, float]:
    """The leader's command (m), for a scenario whose command terms are steps from t = 0."""
    x, y, z = (sum(term.value for term in getattr(scenario.command, axis)) for axis in "xyz")
    return x, y, z


def _command_problems(sc: schema.Scenario) -> list[str]:
    problems = []
    for axis in "xyz":
        for i, term in enumerate(getattr(sc.command, axis)):
            key = f"command.{axis}[{i}]"
            if not isinstance(term, schema.StepTerm):
                problems.append(f"{key}: a {term.kind} term varies in time; the SSP carries "
                                "a constant command only (step terms from t = 0)")
            elif term.start != 0.0 or term.duration is not None:
                problems.append(f"{key}: a step at {term.start} s"
                                + ("" if term.duration is None else
                                   f" lasting {term.duration} s")
                                + "; the SSP carries a constant command only (start = 0, "
                                  "no duration)")
    return problems


def _formation_problems(sc: schema.Scenario) -> list[str]:
    if not sc.formation.switches:
        return []
    return [f"formation.switches: {len(sc.formation.switches)} geometry switch(es); the SSP "
            "carries constant separations only"]


def _link_problems(sc: schema.Scenario) -> list[str]:
    h = sc.simulation.step
    leader = sc.leader.name
    direct = {k.receiver: i for i, k in enumerate(sc.links) if k.sender == leader}
    problems = [f"links: no link {leader} -> {f.name}; the SSP carries direct links from the "
                f"leader only (no relayed data)" for f in sc.followers if f.name not in direct]
    for i in direct.values():
        link = sc.links[i]
        key = f"links[{i}]"
        for name in ("delay_states", "delay_outputs"):
            delay = getattr(link, name)
            if delay > h * (1.0 + WHOLE_STEPS):
                problems.append(f"{key}.{name}: {delay} s is more than one step ({h} s); "
                                "the SSP carries the smallest delay only (at most one step)")
        if link.down:
            problems.append(f"{key}.down: {len(link.down)} down window(s); the SSP carries "
                            "links that are always up")
        if link.loss > 0.0:
            problems.append(f"{key}.loss: {link.loss}; the SSP carries links without loss")
        if link.rate is not None and round(1.0 / (link.rate * h)) != 1:
            problems.append(f"{key}.rate: {link.rate} Hz is below one sample per step; the "
                            f"SSP carries links that send every step ({1.0 / h:.10g} Hz)")
    return problems


def _compensation_problems(sc: schema.Scenario) -> list[str]:
    why = ("the SSP's followers take the leader's data as the link FMU holds it: the package "
           "has no block that predicts the leader over the data's age (a connection's "
           "linear transformation scales one signal, it cannot add a velocity to a "
           "position); use \"none\"")
    problems = []
    if sc.design.compensation != "none":
        problems.append(f"design.compensation: {sc.design.compensation!r}; {why}")
    problems += [f"vehicles[{i}].compensation: {v.compensation!r}; {why}"
                 for i, v in enumerate(sc.vehicles)
                 if v.compensation is not None and v.compensation != "none"]
    return problems


def _algorithm_problems(sc: schema.Scenario) -> list[str]:
    if sc.simulation.algorithm == "jacobi":
        return []
    return [f"simulation.algorithm: {sc.simulation.algorithm!r}; an SSP master exchanges "
            "values only between steps (allowed: 'jacobi')"]
