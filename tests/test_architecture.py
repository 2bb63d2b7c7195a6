"""The import rules of docs/architecture.md hold: which package may import which, no cycle."""

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src" / "cosim_formation"


def modules() -> dict[str, Path]:
    """Dotted module name (``blocks.channel.state``) -> file."""
    out = {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports(path: Path, *, top_level_only: bool) -> set[str]:
    """The cosim_formation modules a file imports (without the prefix)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    if top_level_only:  # also what sits under `if TYPE_CHECKING:` and try blocks
        nodes = [n for stmt in tree.body for n in ast.walk(stmt)
                 if not isinstance(stmt, ast.FunctionDef | ast.ClassDef)]
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
            names += [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        for name in names:
            # the root package (its __version__) may be imported from anywhere
            if name.startswith("cosim_formation.") and ".__" not in "." + name[16:]:
                found.add(name.removeprefix("cosim_formation."))
    return found


def allowed_table() -> dict[str, set[str]]:
    """The table of docs/architecture.md: package -> the packages it may import."""
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    table = {}
    for line in text.splitlines():
        match = re.match(r"^\| `(\w+)` \|([^|]*)\|", line)
        if match:
            table[match.group(1)] = set(re.findall(r"`(\w+)`", match.group(2)))
    return table


def package_of(module: str) -> str:
    return module.split(".")[0]


def test_every_package_imports_only_what_the_architecture_page_allows():
    table = allowed_table()
    mods = modules()
    problems = []
    for name, path in mods.items():
        if not name:
            continue
        pkg = package_of(name)
        assert pkg in table, f"docs/architecture.md has no row for {pkg!r}"
        for target in imports(path, top_level_only=False):
            other = package_of(target)
            if other != pkg and other not in table[pkg]:
                problems.append(f"{name} imports {target}")
    assert not problems, problems
    assert set(table) == {package_of(m) for m in mods if m}


def test_no_import_cycle_inside_a_package():
    mods = modules()
    graph = {}
    for name, path in mods.items():
        targets = set()
        for target in imports(path, top_level_only=True):
            while target and target not in mods:  # `from pkg.mod import name`
                target = target.rpartition(".")[0]
            # a package's __init__ re-exports its modules: importing it is no cycle
            if target and target != name and package_of(target) == package_of(name) \
                    and not name.startswith(target + "."):
                targets.add(target)
        graph[name] = targets
    state: dict[str, int] = {}
    cycles = []

    def visit(node, stack):
        state[node] = 1
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycles.append([*stack[stack.index(nxt):], nxt])
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for node in graph:
        if node not in state:
            visit(node, [node])
    assert not cycles, cycles
