"""The import rules of docs/architecture.md hold: which package may import which, no cycle.

What counts as an import of a module ``M`` (every one that :func:`ast.walk` finds in ``M``:
at module level, inside functions, under ``if TYPE_CHECKING:``, in try blocks):

- ``import p.q.r`` and ``from p.q.r import name``: the module ``p.q.r``;
- ``from p.q import r`` where ``p/q/r.py`` (or ``p/q/r/``) exists: the module ``p.q.r``;
  where it does not, ``r`` is a name that ``p/q/__init__.py`` defines: the module ``p.q``;
- relative imports the same, resolved against ``M``'s package;
- ``importlib.import_module`` with a constant name, or ``f"{__name__}.x"``: that module;
  a name built at run time below ``__name__`` (a PEP 562 ``__getattr__`` that picks
  the module from a table): every module of that package (any of them may be loaded);
- each package that the import runs first (``p`` and ``p.q`` for ``p.q.r``), except the
  packages that contain ``M``.

The last rule is the one about re-exports. Python runs a package's ``__init__`` before any
of its modules, so when ``M`` runs, the packages around it have been started already, and
importing one of their modules runs no ``__init__`` again: ``p/__init__.py`` importing
``p.a`` while ``p.a`` imports ``p.b`` is no cycle. But ``p.a`` doing ``from p import name``
for a name that ``p/__init__.py`` defines (or re-exports) reads a half-run ``__init__``:
that is an import of ``p``, and a cycle when ``p/__init__.py`` imports ``p.a``. A module
outside ``p`` that imports ``p.a`` runs ``p/__init__.py`` first, and so imports ``p`` too.

Two graphs have no cycle: the modules', and the packages' (the units of the table of
docs/architecture.md: ``fmu``, ``scenario``, ``cli``, ...; a package imports another when
one of its modules imports one of the other's).
"""

from __future__ import annotations

import ast
import re
from collections import deque
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src" / "cosim_formation"


def modules(root: Path) -> dict[str, Path]:
    """The modules of the package in folder ``root``: dotted name -> file.

    Names are absolute: ``cosim_formation.blocks.channel.state``; a package's name is that
    of its ``__init__.py``.
    """
    out = {}
    for path in root.rglob("*.py"):
        parts = (root.name, *path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_package(name: str, mods: Mapping[str, Path]) -> bool:
    return mods[name].name == "__init__.py"


def _import_module_target(call: ast.Call, name: str, mods: Mapping[str, Path]) -> set[str]:
    """What an ``importlib.import_module(...)`` call in module ``name`` may import."""
    func = call.func
    called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if called != "import_module" or not call.args:
        return set()
    arg = call.args[0]
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return {arg.value}
    if not isinstance(arg, ast.JoinedStr) or not arg.values:
        return set()
    first, rest = arg.values[0], arg.values[1:]
    if not (isinstance(first, ast.FormattedValue) and isinstance(first.value, ast.Name)
            and first.value.id == "__name__"):
        return set()
    if all(isinstance(v, ast.Constant) for v in rest):
        return {name + "".join(str(v.value) for v in rest if isinstance(v, ast.Constant))}
    return {m for m in mods if m.rpartition(".")[0] == name}


def _named(name: str, tree: ast.AST, mods: Mapping[str, Path]) -> set[str]:
    """The modules that the import statements of module ``name`` name."""
    package = name if _is_package(name, mods) else name.rpartition(".")[0]
    named = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            named.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                named.add(sub if sub in mods else source)
        elif isinstance(node, ast.Call):
            named.update(_import_module_target(node, name, mods))
    return named


def imports(name: str, mods: Mapping[str, Path]) -> set[str]:
    """The modules of ``mods`` that module ``name`` imports (see the module docstring)."""
    tree = ast.parse(mods[name].read_text(encoding="utf-8"))
    own = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 2)}
    if not _is_package(name, mods):
        own.discard(name)
    found = set()
    for target in _named(name, tree, mods):
        parts = target.split(".")
        for i in range(1, len(parts) + 1):
            prefix = ".".join(parts[:i])
            if prefix in mods and (prefix == target or prefix not in own):
                found.add(prefix)
    found.discard(name)
    return found


def import_graph(mods: Mapping[str, Path]) -> dict[str, set[str]]:
    """Module -> the modules it imports."""
    return {name: imports(name, mods) for name in mods}


def unit_of(module: str) -> str:
    """The unit of the architecture table a module belongs to: ``x.fmu.slave`` -> ``fmu``.

    The root package's ``__init__`` (``x``) is its own unit, ``x``.
    """
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def package_graph(graph: Mapping[str, Iterable[str]]) -> dict[str, set[str]]:
    """Unit -> the other units its modules import."""
    out: dict[str, set[str]] = {}
    for name, targets in graph.items():
        unit = unit_of(name)
        out.setdefault(unit, set()).update(unit_of(t) for t in targets)
    for unit, targets in out.items():
        targets.discard(unit)
    return out


def _components(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """The strongly connected components of ``graph`` (scipy's, not the package's own)."""
    nodes = sorted(set(graph) | {n for targets in graph.values() for n in targets})
    at = {n: i for i, n in enumerate(nodes)}
    edges = [(at[a], at[b]) for a, targets in graph.items() for b in targets]
    rows, cols = zip(*edges, strict=True) if edges else ((), ())
    matrix = csr_matrix((np.ones(len(edges)), (rows, cols)), shape=(len(nodes),) * 2)
    _, labels = connected_components(matrix, directed=True, connection="strong")
    groups: dict[int, list[str]] = {}
    for node, label in zip(nodes, labels, strict=True):
        groups.setdefault(int(label), []).append(node)
    return [sorted(g) for g in groups.values()]


def _shortest_cycle(graph: Mapping[str, Iterable[str]], start: str,
                    inside: set[str]) -> list[str]:
    """The shortest cycle from ``start`` back to it through the nodes of ``inside``."""
    previous: dict[str, str] = {}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        for nxt in sorted(graph.get(node, ())):
            if nxt == start:
                path = [node]
                while path[-1] != start:
                    path.append(previous[path[-1]])
                return [*reversed(path), start]
            if nxt in inside and nxt not in previous:
                previous[nxt] = node
                queue.append(nxt)
    raise AssertionError(f"{start} is on no cycle")  # pragma: no cover


def find_cycles(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """The import cycles of ``graph``: the shortest one through each node that is on one.

    Each cycle is a list of nodes that starts and ends with the same node, rotated to start
    at its smallest; the same cycle found from several of its nodes is listed once.
    """
    cycles: list[list[str]] = []
    for component in _components(graph):
        inside = set(component)
        if len(component) == 1 and component[0] not in graph.get(component[0], ()):
            continue
        for node in component:
            ring = _shortest_cycle(graph, node, inside)[:-1]
            first = ring.index(min(ring))
            ring = ring[first:] + ring[:first]
            cycle = [*ring, ring[0]]
            if cycle not in cycles:
                cycles.append(cycle)
    return sorted(cycles)


def allowed_table() -> dict[str, set[str]]:
    """The table of docs/architecture.md: package -> the packages it may import."""
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    table = {}
    for line in text.splitlines():
        match = re.match(r"^\| `(\w+)` \|([^|]*)\|", line)
        if match:
            table[match.group(1)] = set(re.findall(r"`(\w+)`", match.group(2)))
    return table


def _show(cycles: list[list[str]]) -> str:
    """The cycles one a line, the package's name left out: ``fmu.a -> fmu.b -> fmu.a``."""
    prefix = SRC.name + "."
    return "\n".join(" -> ".join(m.removeprefix(prefix) for m in cycle) for cycle in cycles)


def test_every_package_imports_only_what_the_architecture_page_allows():
    table = allowed_table()
    mods = modules(SRC)
    graph = import_graph(mods)
    root = SRC.name
    problems = []
    for name, targets in graph.items():
        if name == root:
            continue
        unit = unit_of(name)
        assert unit in table, f"docs/architecture.md has no row for {unit!r}"
        for target in targets:
            # the root package (its __version__) may be imported from anywhere
            other = unit_of(target)
            if other not in (unit, root) and other not in table[unit]:
                problems.append(f"{name} imports {target}")
    assert not problems, problems
    assert set(table) == {unit_of(m) for m in mods if m != root}


def test_no_import_cycle_between_modules():
    cycles = find_cycles(import_graph(modules(SRC)))
    assert not cycles, "import cycles:\n" + _show(cycles)


def test_no_import_cycle_between_packages():
    cycles = find_cycles(package_graph(import_graph(modules(SRC))))
    assert not cycles, "import cycles between packages:\n" + _show(cycles)


def _fake_package(root: Path, files: dict[str, str]) -> Path:
    package = root / "fake"
    for relative, text in files.items():
        path = package / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return package


def test_the_checker_finds_a_cycle_through_a_function_level_import(tmp_path):
    package = _fake_package(tmp_path, {
        "__init__.py": "",
        "a.py": "from fake.b import g\n\ndef f():\n    return g()\n",
        "b.py": "def g():\n    from fake import a\n    return a\n",
        "c.py": "import fake.a\n",
    })
    graph = import_graph(modules(package))
    assert graph == {"fake": set(), "fake.a": {"fake.b"}, "fake.b": {"fake.a"},
                     "fake.c": {"fake.a"}}
    assert find_cycles(graph) == [["fake.a", "fake.b", "fake.a"]]


def test_the_checker_tells_a_re_export_from_a_cycle_through_an_init(tmp_path):
    files = {
        "__init__.py": "",
        "p/__init__.py": "from fake.p.a import f\nfrom .b import g\n",
        "p/a.py": "from fake.p import b\nfrom fake.p.b import g\n\ndef f():\n    return g\n",
        "p/b.py": "def g():\n    return 1\n",
        "q.py": "from fake.p.b import g\n",
    }
    graph = import_graph(modules(_fake_package(tmp_path, files)))
    # a module of p imports its siblings: no cycle through p/__init__.py
    assert graph["fake.p.a"] == {"fake.p.b"}
    # a module outside p runs p/__init__.py first
    assert graph["fake.q"] == {"fake.p", "fake.p.b"}
    assert find_cycles(graph) == []
    # a name that p/__init__.py defines, read by a module it imports: a cycle
    files["p/b.py"] = "def g():\n    from fake.p import f\n    return f\n"
    graph = import_graph(modules(_fake_package(tmp_path, files)))
    assert find_cycles(graph) == [["fake.p", "fake.p.a", "fake.p.b", "fake.p"],
                                  ["fake.p", "fake.p.b", "fake.p"]]


def test_the_checker_finds_a_cycle_between_packages(tmp_path):
    package = _fake_package(tmp_path, {
        "__init__.py": "",
        "low/__init__.py": "",
        "low/base.py": "try:\n    import fake.high.top\nexcept ImportError:\n    pass\n",
        "high/__init__.py": "",
        "high/top.py": "",
        "high/user.py": "from fake.low import base\n",
    })
    graph = import_graph(modules(package))
    assert find_cycles(graph) == []  # no module cycle ...
    assert find_cycles(package_graph(graph)) == [["high", "low", "high"]]  # ... but this


def test_the_checker_follows_import_module_and_relative_imports(tmp_path):
    package = _fake_package(tmp_path, {
        "__init__.py": "",
        "lazy/__init__.py": ("import importlib\n\ndef __getattr__(name):\n"
                             "    return importlib.import_module(f'{__name__}.{name}')\n"),
        "lazy/one.py": "from ..eager import two\n",
        "eager/__init__.py": ("import importlib\n\ndef load():\n"
                              "    return importlib.import_module(f'{__name__}.two')\n"),
        "eager/two.py": "def f():\n    from fake.lazy import something\n",
    })
    graph = import_graph(modules(package))
    assert graph["fake.lazy"] == {"fake.lazy.one"}
    assert graph["fake.eager"] == {"fake.eager.two"}
    assert graph["fake.lazy.one"] == {"fake.eager", "fake.eager.two"}
    assert find_cycles(graph) == [
        ["fake.eager", "fake.eager.two", "fake.lazy", "fake.lazy.one", "fake.eager"],
        ["fake.eager.two", "fake.lazy", "fake.lazy.one", "fake.eager.two"],
    ]
