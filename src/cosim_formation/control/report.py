"""The text form of an :class:`~cosim_formation.control.analysis.Analysis`."""

from __future__ import annotations

import math
from typing import Any


def format_report(data: dict[str, Any]) -> str:
    """Format a readable summary of the analysis data (the dict of ``Analysis.to_dict``).

    Parameters
    ----------
    data : dict
        Analysis data.

    Returns
    -------
    str
        Several lines of text, ending with a newline.

    """
    leader, follower, closed = data["leader"], data["follower"], data["closed_loop"]
    appendix = leader["appendix_gain"]
    lines = [
        "Leader ({} gain, m = {:g} kg)".format(leader["method"], leader["mass"]),
        "  desired poles        " + _poles(leader["desired_poles"]),
        "  placed poles: largest distance to the desired ones {:.2e}".format(
            leader["pole_error_max"]),
        "  Appendix gain: largest pole distance {:.4f} ({:.1%} of |pole|), Hurwitz: {}".format(
            appendix["pole_error_max"], appendix["pole_error_max_relative"],
            "yes" if appendix["hurwitz"] else "NO"),
        "  ||G_L||_inf = {:.4f} ({:+.2f} dB) at {:.4f} rad/s   (r -> Y_L)".format(
            leader["G_L_hinf_norm"], 20.0 * math.log10(leader["G_L_hinf_norm"]),
            leader["G_L_peak_frequency"]),
        "",
        "Follower (LQR-PI, m = {:g} kg)".format(follower["mass"]),
        "  controllability rank of (A_F, B_F): {} of {}".format(
            follower["controllability_rank"], follower["n_states"]),
        "  augmented system: {} states, controllability rank {} (leader block "
        "not reachable, Hurwitz)".format(follower["augmented_states"],
                                         follower["augmented_controllability_rank"]),
        "  Riccati residual (largest entry): {:.2e}".format(follower["riccati_residual"]),
        "  ||K||_inf = {:.4f}   ({})".format(follower["K_inf_norm"],
                                             follower["K_inf_norm_definition"]),
        "",
        "Augmented closed loop A~ - B~ K (Definition 1)",
        "  {} poles, largest real part {:.4f}: {}".format(
            len(closed["poles"]), closed["max_real_part"],
            "stable" if closed["hurwitz"] else "NOT stable"),
        "  H-inf norm of {} = {:.4f} = {:.2f} dB at {:.3f} rad/s (paper: {} dB, {})".format(
            closed["system"], closed["hinf_norm"], closed["hinf_norm_db"],
            closed["peak_frequency"], closed["paper_hinf_norm_db"], closed["paper_hinf_norm"]),
        "    = " + closed["system_description"],
        "  other transfers of the closed loop:",
    ]
    for name, norm in closed["candidates"].items():
        lines.append("    {:14s} {:8.4f}  {:7.2f} dB  at {:.3g} rad/s".format(
            name, norm["hinf_norm"], norm["hinf_norm_db"], norm["peak_frequency"]))
    if "compensation" in data:
        lines += _compensation_lines(data["compensation"])
    return "\n".join(lines) + "\n"


def _compensation_lines(comp: dict[str, Any]) -> list[str]:
    """The delay compensation part: feed-forward check and the frequency response."""
    modes = comp["modes"]
    shift = max(m["largest_pole_shift"] for m in modes.values())
    norms = [n for m in modes.values() for n in m["hinf_norm"]]
    ages = ", ".join(f"{a:g}" for a in comp["ages"])
    lines = [
        "",
        "Delay compensation (the scenario's: {}), a feed-forward of received data".format(
            comp["mode"]),
        "  every mode at ages {} s: poles move by at most {:.1e}; H-inf U -> dY {:.4f} to "
        "{:.4f} (design {:.4f})".format(ages, shift, min(norms), max(norms),
                                       comp["design_hinf_norm"]),
        "  |formation error| / |leader motion| along y at w = {} rad/s:".format(
            ", ".join(f"{w:g}" for w in comp["omega"])),
    ]
    for name, m in modes.items():
        for age, gains in m["error_per_motion"].items():
            lines.append(f"    {name:9s} data {age:>3s} s old  "
                         + "  ".join(f"{g:.2e}" for g in gains))
    return lines


def _poles(pairs: list[list[float]]) -> str:
    return ", ".join(f"{re:.4f}{im:+.4f}j" for re, im in pairs)
