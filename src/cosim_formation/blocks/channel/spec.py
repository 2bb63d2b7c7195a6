"""The channel's C core: its configuration (topology), its variables and their values.

The core (``channel_core.c``, beside this module) reproduces
:class:`cosim_formation.blocks.channel.Channel` bit for bit; it runs in the compiled step
loop and, behind the discrete blocks' FMI 2.0 or 3.0 interface
(:mod:`cosim_formation.export.block_fmu`), as the channel FMU. Its *topology* is fixed
by the configuration (:func:`channel_spec`): the vehicles, the streams (name, size,
units), the directed links, the taps (receiver, origin) and how many down windows each
link can have. Everything else is a parameter, so that one configuration serves every
scenario with that topology: the base step ``h``, each link's delays (s, per stream),
loss probability, send period (base steps) and down windows, the seed, the relay policy
and the values held before any sample arrives. FMI 3.0 has the same variables
(``Float64`` for Real, ``Int32`` for Integer; the Int32 value references follow the
Float64 ones, and ``time`` comes last).

Variables (``[e]`` is the 1-based element of a stream):

- parameters: ``h``; per link ``{sender}__to__{receiver}__delay_{stream}``, ``..__loss``,
  ``..__down_start[w]``, ``..__down_end[w]`` (Real) and ``..__period`` (Integer);
  ``{origin}__{stream}_initial[e]``; Integer ``seed``, ``seed_high``, ``seed_top`` (the
  seed is ``seed_top * 2**62 + seed_high * 2**31 + seed``, any 64-bit seed) and ``relay``
  (0 newest, 1 shortest, 2 none);
- inputs: ``{sender}__{stream}[e]`` for every vehicle that sends on a link;
- outputs: ``{receiver}__{origin}__{stream}[e]`` and ``{receiver}__{origin}__{stream}_age``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.blocks.channel.layout import RELAY_POLICIES
from cosim_formation.blocks.channel.links import Link, Stream
from cosim_formation.errors import ExportError
from cosim_formation.native.core import (
    PCG64,
    CoreSpec,
    Variable,
    c_array,
    c_string,
    seed_parts,
)

#: The core's C file, beside this module; numpy's generator in C, shared with other cores
CORE = Path(__file__).with_name("channel_core.c")
#: The functions the core offers the compiled loop besides the ABI (kernel.py)
EXPORTS = ("ch_use_ring", "ch_count_into", "ch_stream_length", "ch_copy_stream",
           "ch_rng_state", "ch_last_step")


@dataclass(frozen=True)
class ChannelTopology:
    """What a channel FMU fixes when it is built.

    Parameters
    ----------
    vehicles : tuple of str
        Every node, in order.
    streams : tuple of Stream
        What each sender sends.
    links : tuple of (str, str)
        (sender, receiver) of each directed link, in order.
    taps : tuple of (str, str)
        (receiver, origin) pairs whose held samples are outputs.
    windows : int
        Down windows each link can have (unused ones stay empty, ``[0, 0)``).

    """

    vehicles: tuple[str, ...]
    streams: tuple[Stream, ...]
    links: tuple[tuple[str, str], ...]
    taps: tuple[tuple[str, str], ...]
    windows: int = 1

    def __post_init__(self) -> None:
        index = set(self.vehicles)
        if len(index) != len(self.vehicles) or not self.vehicles:
            raise ExportError(f"channel FMU: vehicles must be distinct and not empty, got "
                              f"{list(self.vehicles)}")
        if not self.streams or not self.links or not self.taps:
            raise ExportError("channel FMU: needs at least one stream, one link and one tap")
        for s, r in (*self.links, *self.taps):
            if s not in index or r not in index or s == r:
                raise ExportError(f"channel FMU: ({s!r}, {r!r}) must name two different "
                                  f"vehicles of {list(self.vehicles)}")
        if len(set(self.links)) != len(self.links):
            raise ExportError("channel FMU: a link (sender, receiver) appears twice in "
                              f"{list(self.links)}")
        if self.windows < 1:
            raise ExportError(f"channel FMU: windows must be >= 1, got {self.windows}")

    @property
    def senders(self) -> list[str]:
        """The vehicles that send on a link, in vehicle order."""
        return [v for v in self.vehicles if any(s == v for s, _ in self.links)]

    @property
    def tracked(self) -> list[str]:
        """The origins some tap reads, in vehicle order."""
        origins = {o for _, o in self.taps}
        return [v for v in self.vehicles if v in origins]

    @property
    def total_size(self) -> int:
        """Elements of all streams together."""
        return sum(s.size for s in self.streams)


def link_prefix(sender: str, receiver: str) -> str:
    """The prefix of a link's parameters: ``{sender}__to__{receiver}``."""
    return f"{sender}__to__{receiver}"


def variables(topology: ChannelTopology) -> list[Variable]:
    """Every variable, in value-reference order (Reals first, then Integers).

    Real references: ``h`` 0; then per link ``n_streams + 1 + 2 * windows`` parameters;
    then the initial values, the inputs, the outputs and the ages, each laid out per
    vehicle (or tap) and stream, ``total_size`` Reals per vehicle. Integer references:
    ``seed`` 0, ``seed_high`` 1, ``relay`` 2, the periods from 3, ``seed_top`` last.
    """
    t = topology
    out = [Variable("h", "Real", 0, "parameter", 0.01, "s", "base step")]
    for s, r in t.links:
        p = link_prefix(s, r)
        for st in t.streams:
            out.append(Variable(f"{p}__delay_{st.name}", "Real", len(out), "parameter", 0.0,
                                "s", f"delay of {st.name} on {s}->{r} (whole steps, "
                                "rounded up, >= 1)"))
        out.append(Variable(f"{p}__loss", "Real", len(out), "parameter", 0.0, None,
                            f"probability that a transmission on {s}->{r} is lost"))
        for label in ("start", "end"):
            for w in range(t.windows):
                out.append(Variable(f"{p}__down_{label}[{w + 1}]", "Real", len(out),
                                    "parameter", 0.0, "s",
                                    f"down window {w + 1} of {s}->{r}: {label}"))
    for o in t.tracked:
        out += _per_stream(t, out, lambda st, e, o=o: f"{o}__{st.name}_initial[{e + 1}]",
                           "parameter", f"held before any sample of {o} arrives")
    for v in t.senders:
        out += _per_stream(t, out, lambda st, e, v=v: f"{v}__{st.name}[{e + 1}]", "input",
                           f"what {v} sends")
    for r, o in t.taps:
        out += _per_stream(t, out, lambda st, e, r=r, o=o: f"{r}__{o}__{st.name}[{e + 1}]",
                           "output", f"the newest sample of {o} held by {r}")
    for r, o in t.taps:
        for st in t.streams:
            out.append(Variable(f"{r}__{o}__{st.name}_age", "Real", len(out), "output", None,
                                "s", f"age of the sample of {o}'s {st.name} held by {r}"))
    integers = [Variable("seed", "Integer", 0, "parameter", 0, None,
                         "seed of the loss generator, low 31 bits"),
                Variable("seed_high", "Integer", 1, "parameter", 0, None,
                         "seed of the loss generator: bits 31 to 61"),
                Variable("relay", "Integer", 2, "parameter", 0, None,
                         "relay policy: 0 newest, 1 shortest, 2 none")]
    integers += [Variable(f"{link_prefix(s, r)}__period", "Integer", 3 + i, "parameter", 1,
                          None, f"{s}->{r} sends every period base steps")
                 for i, (s, r) in enumerate(t.links)]
    integers.append(Variable("seed_top", "Integer", len(integers), "parameter", 0, None,
                             "seed of the loss generator: bits 62 and 63 (0 to 3)"))
    return out + integers


def _per_stream(t: ChannelTopology, before: list[Variable], name: Any, causality: str,
                description: str) -> list[Variable]:
    start = 0.0 if causality != "output" else None
    return [Variable(name(st, e), "Real", len(before) + i, causality, start,
                     st.unit[e] if isinstance(st.unit, tuple) else st.unit, description)
            for i, (st, e) in enumerate((st, e) for st in t.streams for e in range(st.size))]


def start_values(topology: ChannelTopology, *, links: Sequence[Link],
                 initial: Mapping[str, Mapping[str, Any]], step: float, seed: int = 0,
                 relay: str = "newest") -> dict[str, float | int]:
    """The parameter values that make the FMU the Python channel of these arguments.

    Parameters
    ----------
    topology : ChannelTopology
        The FMU's topology; ``links`` must be its links, in order.
    links : sequence of Link
        Delays (s), down windows, loss, period of each link.
    initial : mapping of str to mapping of str to array_like
        origin -> stream -> value held before any sample arrives (missing: zeros).
    step : float
        Base step h, s.
    seed : int
        Seed of the loss generator, 0 <= seed < 2**64.
    relay : {"newest", "shortest", "none"}
        Relay policy.

    Returns
    -------
    dict of str to float or int
        Variable name -> value.

    Raises
    ------
    ExportError
        Links that do not match the topology, too many down windows, a seed out of range.

    """
    t = topology
    if [(k.sender, k.receiver) for k in links] != list(t.links):
        raise ExportError(f"channel FMU: the links {[k.label for k in links]} are not the "
                          f"FMU's {[f'{s}->{r}' for s, r in t.links]}")
    if relay not in RELAY_POLICIES:
        raise ExportError(f"channel FMU: relay {relay!r}; allowed {RELAY_POLICIES}")
    try:
        seed_values = seed_parts(seed)
    except ExportError as exc:
        raise ExportError(f"channel FMU: {exc}") from exc
    values: dict[str, float | int] = {"h": float(step), **seed_values,
                                      "relay": RELAY_POLICIES.index(relay)}
    for k in links:
        p = link_prefix(k.sender, k.receiver)
        if len(k.down) > t.windows:
            raise ExportError(f"channel FMU: link {k.label} has {len(k.down)} down windows; "
                              f"the FMU carries {t.windows}")
        for st in t.streams:
            values[f"{p}__delay_{st.name}"] = float(k.delays.get(st.name, 0.0))
        values[f"{p}__loss"] = float(k.loss)
        values[f"{p}__period"] = int(k.period)
        for w, (a, b) in enumerate(k.down):
            values[f"{p}__down_start[{w + 1}]"] = float(a)
            values[f"{p}__down_end[{w + 1}]"] = float(b)
    for o in t.tracked:
        for st in t.streams:
            value = np.zeros(st.size)
            if st.name in initial.get(o, {}):
                value = np.asarray(initial[o][st.name], dtype=float).reshape(st.size)
            for e in range(st.size):
                values[f"{o}__{st.name}_initial[{e + 1}]"] = float(value[e])
    return values


def config_text(topology: ChannelTopology, names: list[Variable]) -> str:
    """The core's part of ``block_config.h``: sizes, value references, topology."""
    t = topology
    index = {v: i for i, v in enumerate(t.vehicles)}
    tracked = t.tracked
    tpos = {v: i for i, v in enumerate(tracked)}
    reals = [v for v in names if v.kind == "Real"]
    n_link = len(t.streams) + 1 + 2 * t.windows
    vr_initial = 1 + len(t.links) * n_link
    vr_input = vr_initial + len(tracked) * t.total_size
    vr_output = vr_input + len(t.senders) * t.total_size
    vr_age = vr_output + len(t.taps) * t.total_size
    if vr_age + len(t.taps) * len(t.streams) != len(reals):  # pragma: no cover - layout
        raise ExportError("channel FMU: the value references do not follow the layout")
    own = [(index[v], tpos[v], p) for p, v in enumerate(t.senders) if v in tpos]
    offsets = np.cumsum([0, *[s.size for s in t.streams]])[:-1].tolist()
    lines = [
        "/* The channel's topology (cosim_formation.blocks.channel.spec). */",
        f"#define CH_N_NODES {len(t.vehicles)}", f"#define CH_N_STREAMS {len(t.streams)}",
        f"#define CH_N_LINKS {len(t.links)}", f"#define CH_N_TRACKED {len(tracked)}",
        f"#define CH_N_TAPS {len(t.taps)}", f"#define CH_N_WINDOWS {t.windows}",
        f"#define CH_N_OWN {len(own)}", f"#define CH_TOTAL_SIZE {t.total_size}",
        "#define CH_VR_H 0", "#define CH_VR_LINK 1", f"#define CH_LINK_STRIDE {n_link}",
        f"#define CH_VR_INITIAL {vr_initial}", f"#define CH_VR_INPUT {vr_input}",
        f"#define CH_VR_OUTPUT {vr_output}", f"#define CH_VR_AGE {vr_age}",
        "#define CH_VI_SEED 0", "#define CH_VI_SEED_HIGH 1", "#define CH_VI_RELAY 2",
        "#define CH_VI_PERIOD 3", f"#define CH_VI_SEED_TOP {3 + len(t.links)}", "",
    ]
    text = "\n".join(lines)
    text += c_array("int", "ch_stream_size", [s.size for s in t.streams])
    text += c_array("int", "ch_stream_offset", offsets)
    text += c_array("int", "ch_sender", [index[s] for s, _ in t.links])
    text += c_array("int", "ch_receiver", [index[r] for _, r in t.links])
    text += c_array("char *const", "ch_link_name", [c_string(f"{s}->{r}") for s, r in t.links])
    text += c_array("int", "ch_tracked", [index[o] for o in tracked])
    text += c_array("int", "ch_tap_receiver", [index[r] for r, _ in t.taps])
    text += c_array("int", "ch_tap_tracked", [tpos[o] for _, o in t.taps])
    text += c_array("int", "ch_own_node", [n for n, _, _ in own])
    text += c_array("int", "ch_own_tracked", [o for _, o, _ in own])
    return text + c_array("int", "ch_own_input", [p for _, _, p in own])


def channel_spec(topology: ChannelTopology, *, identifier: str = "Channel") -> CoreSpec:
    """The channel core's configuration of ``topology``: variables, files, topology."""
    names = variables(topology)
    return CoreSpec(
        identifier=identifier,
        description="Communication channel: delays in whole steps, down windows, "
                    "seeded loss, send rates, relay (newest, shortest, none)",
        variables=tuple(names), core=CORE, headers=(PCG64[1],), support=(PCG64[0],),
        feedthrough=False,
        # no direct feedthrough: every delay is at least one base step
        dependencies={v.name: () for v in names if v.causality == "output"},
        config=config_text(topology, names), exports=EXPORTS, step_size="h",
        # the grid, and the delays that size the rings of packets in flight
        fixed=("h", *(v.name for v in names if "__delay_" in v.name)))
