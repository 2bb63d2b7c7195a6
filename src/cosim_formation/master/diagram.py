"""Build a block diagram, then check it whole.

:class:`Diagram` collects blocks and connections ``"block.output" -> "block.input"``.
:meth:`Diagram.check` finds every problem at once (duplicate block names, unknown blocks or
ports, an output used as a destination, inputs wired twice or not at all, type, shape and
unit mismatches, loops of direct feedthrough with no delay) and raises one
:class:`~cosim_formation.errors.DiagramError` listing them, one per line. A diagram that
passes gives a :class:`Wiring`: the blocks in feedthrough order and the source of each input.

For the Gauss-Seidel master, ``check(sequential=True)`` keeps the blocks in the order they
were added (the order in which they are stepped) and also reports every connection into a
feedthrough input whose source block is not added before the block that reads it.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass

from cosim_formation.errors import DiagramError
from cosim_formation.master.block import Block, Port


@dataclass(frozen=True)
class Endpoint:
    """A port of a block, written ``"block.port"``."""

    block: str
    port: str

    def __str__(self) -> str:
        return f"{self.block}.{self.port}"


@dataclass(frozen=True)
class Wiring:
    """A checked diagram.

    Attributes
    ----------
    blocks : tuple of Block
        Every block, in an order that respects direct feedthrough (a source before the
        blocks that read it through a feedthrough input); ties keep the order of addition.
        For a sequential check: the order of addition itself (checked to respect it).
    sources : mapping of Endpoint to Endpoint
        The output wired to each input.

    """

    blocks: tuple[Block, ...]
    sources: Mapping[Endpoint, Endpoint]


class Diagram:
    """Blocks and the connections between their ports.

    Examples
    --------
    >>> d = Diagram()                                             # doctest: +SKIP
    >>> d.add(plant); d.add(ctrl)                                 # doctest: +SKIP
    >>> d.connect("plant.x", "ctrl.x"); d.connect("ctrl.u", "plant.u1")  # doctest: +SKIP
    >>> wiring = d.check()                                        # doctest: +SKIP

    """

    def __init__(self) -> None:
        self._blocks: list[Block] = []
        self._connections: list[tuple[str, str]] = []

    @property
    def blocks(self) -> dict[str, Block]:
        """The blocks by name (the first of duplicates)."""
        result: dict[str, Block] = {}
        for block in self._blocks:
            result.setdefault(block.name, block)
        return result

    def add(self, *blocks: Block) -> Diagram:
        """Add blocks; returns the diagram so that calls can be chained."""
        for block in blocks:
            if not isinstance(block, Block):
                raise DiagramError(f"{block!r} is not a Block")
            self._blocks.append(block)
        return self

    def connect(self, source: str, destination: str) -> Diagram:
        """Wire the output ``source`` (``"block.port"``) to the input ``destination``."""
        self._connections.append((source, destination))
        return self

    def check(self, *, sequential: bool = False) -> Wiring:
        """Check the whole diagram.

        Parameters
        ----------
        sequential : bool
            Keep the order of addition (Gauss-Seidel stepping) and report every block that
            comes before a block it reads through a feedthrough input.

        Returns
        -------
        Wiring
            The blocks in feedthrough order and the source of every input.

        Raises
        ------
        DiagramError
            Listing every problem found, one per line.

        """
        problems: list[str] = []
        blocks = _unique_blocks(self._blocks, problems)
        sources = _resolve_connections(self._connections, blocks, problems)
        _check_inputs_wired(blocks, sources, problems)
        order = _feedthrough_order(blocks, sources, problems)
        if sequential and not problems:
            _sequential_problems(blocks, sources, problems)
            order = list(blocks.values())
        if problems:
            head = f"the diagram has {len(problems)} problem(s):"
            raise DiagramError("\n  ".join([head, *problems]))
        return Wiring(blocks=tuple(order), sources=dict(sources))


def _unique_blocks(blocks: list[Block], problems: list[str]) -> dict[str, Block]:
    result: dict[str, Block] = {}
    for block in blocks:
        other = result.get(block.name)
        if other is None:
            result[block.name] = block
        elif other is not block:
            problems.append(
                f"duplicate block name {block.name!r}: {other!r} and {block!r}"
            )
        else:
            problems.append(f"block {block.name!r} was added twice")
    return result


def _lookup(
    text: str, blocks: Mapping[str, Block], want: str, problems: list[str]
) -> tuple[Endpoint, Port] | None:
    parts = text.split(".") if isinstance(text, str) else []
    if len(parts) != 2 or not all(parts):
        problems.append(f"endpoint {text!r} is not of the form 'block.port'")
        return None
    end = Endpoint(parts[0], parts[1])
    block = blocks.get(end.block)
    if block is None:
        problems.append(f"{want} {end}: no block {end.block!r} (blocks: {sorted(blocks)})")
        return None
    ports = block.outputs if want == "source" else block.inputs
    port = ports.get(end.port)
    if port is None:
        kind, other = ("output", block.inputs) if want == "source" else ("input", block.outputs)
        hint = f"; {end} is an {'input' if kind == 'output' else 'output'}" if (
            end.port in other) else ""
        problems.append(
            f"{want} {end}: block {end.block!r} has no {kind} {end.port!r}{hint} "
            f"({kind}s: {list(ports)})"
        )
        return None
    return end, port


def _units_match(src: Port, dst: Port) -> bool:
    a, b = src.element_units(), dst.element_units()
    return a is None or b is None or a == b


def _resolve_connections(
    connections: list[tuple[str, str]], blocks: Mapping[str, Block], problems: list[str]
) -> dict[Endpoint, Endpoint]:
    sources: dict[Endpoint, Endpoint] = {}
    for source, destination in connections:
        src = _lookup(source, blocks, "source", problems)
        dst = _lookup(destination, blocks, "destination", problems)
        if src is None or dst is None:
            continue
        (s_end, s_port), (d_end, d_port) = src, dst
        if d_end in sources:
            problems.append(
                f"input {d_end} is wired twice: from {sources[d_end]} and from {s_end}"
            )
            continue
        sources[d_end] = s_end
        if s_port.dtype != d_port.dtype:
            problems.append(
                f"type mismatch {s_end} -> {d_end}: output type {s_port.dtype}, "
                f"input type {d_port.dtype}"
            )
        elif s_port.shape != d_port.shape:
            problems.append(
                f"shape mismatch {s_end} -> {d_end}: output shape {s_port.shape}, "
                f"input shape {d_port.shape}"
            )
        elif not _units_match(s_port, d_port):
            problems.append(
                f"unit mismatch {s_end} -> {d_end}: output unit {s_port.unit!r}, "
                f"input unit {d_port.unit!r}"
            )
    return sources


def _check_inputs_wired(
    blocks: Mapping[str, Block], sources: Mapping[Endpoint, Endpoint], problems: list[str]
) -> None:
    for block in blocks.values():
        for name in block.inputs:
            if Endpoint(block.name, name) not in sources:
                problems.append(f"input {block.name}.{name} is not wired")


def _feedthrough_edges(
    blocks: Mapping[str, Block], sources: Mapping[Endpoint, Endpoint]
) -> dict[str, list[tuple[Endpoint, Endpoint]]]:
    """For each block, the connections (source, destination) that it feeds directly."""
    edges: dict[str, list[tuple[Endpoint, Endpoint]]] = {name: [] for name in blocks}
    for dst, src in sources.items():
        if dst.port in blocks[dst.block].feedthrough:
            edges[src.block].append((src, dst))
    return edges


def _feedthrough_order(
    blocks: Mapping[str, Block], sources: Mapping[Endpoint, Endpoint], problems: list[str]
) -> list[Block]:
    """Order blocks so that each comes after its feedthrough sources; name every loop."""
    edges = _feedthrough_edges(blocks, sources)
    for cycle in _cycles(list(blocks), edges):
        path = " -> ".join(f"{src} -> {dst}" for src, dst in cycle)
        problems.append(f"loop of direct feedthrough with no delay: {path}")
    indegree = {name: 0 for name in blocks}
    for out in edges.values():
        for _, dst in out:
            indegree[dst.block] += 1
    ready = [name for name in blocks if indegree[name] == 0]
    order: list[Block] = []
    rank = {name: i for i, name in enumerate(blocks)}
    while ready:
        ready.sort(key=rank.__getitem__)
        name = ready.pop(0)
        order.append(blocks[name])
        for _, dst in edges[name]:
            indegree[dst.block] -= 1
            if indegree[dst.block] == 0:
                ready.append(dst.block)
    return order


def _sequential_problems(
    blocks: Mapping[str, Block], sources: Mapping[Endpoint, Endpoint], problems: list[str]
) -> None:
    """Every feedthrough connection whose source is stepped after its reader."""
    rank = {name: i for i, name in enumerate(blocks)}
    order = list(blocks)
    for dst, src in sources.items():
        if dst.port in blocks[dst.block].feedthrough and rank[src.block] > rank[dst.block]:
            problems.append(
                f"gauss-seidel order: block {dst.block!r} reads {src} through its feedthrough "
                f"input {dst} but is stepped before {src.block!r} (add {src.block!r} to the "
                f"diagram before {dst.block!r}; order: {order})"
            )


def _cycles(
    names: list[str], edges: Mapping[str, list[tuple[Endpoint, Endpoint]]]
) -> Iterable[list[tuple[Endpoint, Endpoint]]]:
    """One cycle per strongly connected component that has one (Tarjan, then a walk)."""
    for component in _strong_components(names, edges):
        members = set(component)
        start = component[0]
        inner = {n: [e for e in edges[n] if e[1].block in members] for n in component}
        if len(component) == 1 and not inner[start]:
            continue
        yield _walk_cycle(start, inner)


def _walk_cycle(
    start: str, inner: Mapping[str, list[tuple[Endpoint, Endpoint]]]
) -> list[tuple[Endpoint, Endpoint]]:
    """Follow edges inside one component from ``start`` until a block repeats."""
    path: list[tuple[Endpoint, Endpoint]] = []
    seen = {start: 0}
    node = start
    while True:
        edge = inner[node][0]
        path.append(edge)
        node = edge[1].block
        if node in seen:
            return path[seen[node]:]
        seen[node] = len(path)


def _strong_components(
    names: list[str], edges: Mapping[str, list[tuple[Endpoint, Endpoint]]]
) -> list[list[str]]:
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def enter(node: str) -> tuple[str, Iterator[tuple[Endpoint, Endpoint]]]:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        return node, iter(edges[node])

    for root in names:
        if root in index:
            continue
        work = [enter(root)]  # iterative Tarjan: (node, iterator over successors)
        while work:
            node, successors = work[-1]
            for _, dst in successors:
                nxt = dst.block
                if nxt not in index:
                    work.append(enter(nxt))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:  # every successor seen: the node is done
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    at = stack.index(node)  # the node and the members above it
                    component = stack[at:]
                    del stack[at:]
                    on_stack.difference_update(component)
                    components.append(sorted(component, key=names.index))
    return components
