"""The package's import graph: no cycles, and no module importing a higher layer.

Every import counts, those inside functions too (a lazy import is still a dependency).
The layers, lowest first: units and plain physics; the scene; states and the box; files
and kernels; initial states and analysis; the engines; the run loop; what runs whole
simulations (runner, handoff, export, clustered); studies (compare, scan, bench); the CLI.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

LAYERS = [
    ("wetmd.units", "wetmd.errors", "wetmd.records", "wetmd.kernels.laws", "wetmd.kernels.bridge_laws", "wetmd.kernels.geometry",
     "wetmd.plotting",
     "wetmd.progress", "wetmd.ed.flight", "wetmd.ed.collisions", "wetmd.analysis.cooling",
     "wetmd.analysis.growth", "wetmd.md.warp_runtime"),
    ("wetmd.scene",),
    ("wetmd.state", "wetmd.box", "wetmd"),
    ("wetmd.io", "wetmd.kernels"),
    ("wetmd.initial", "wetmd.analysis"),
    ("wetmd.md", "wetmd.ed"),
    ("wetmd.simulation",),
    ("wetmd.runner", "wetmd.handoff", "wetmd.export", "wetmd.clustered"),
    ("wetmd.compare", "wetmd.scan", "wetmd.bench", "wetmd.study"),
    ("wetmd.cli",),
]


def _module(path: Path) -> str:
    if path.parts[len(ROOT.parts)] == "kernels":
        parts = ["wetmd", "kernels", *path.relative_to(ROOT / "kernels").with_suffix("").parts]
    else:
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (installed as ``wetmd.kernels``: the kernels folder)."""
    paths = {_module(p): p for p in [*(ROOT / "wetmd").rglob("*.py"), *(ROOT / "kernels").rglob("*.py")]}
    graph = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
                target = ".".join(base + ([node.module] if node.module else []))
                candidates = [target, *(f"{target}.{alias.name}" for alias in node.names)]
            elif isinstance(node, ast.Import):
                candidates = [alias.name for alias in node.names]
            else:
                continue
            found |= {c for c in candidates if c in paths and c != name}
        graph[name] = found
    return graph


def layer(module: str) -> int:
    """The layer of `module`: that of the longest prefix listed in LAYERS."""
    best, rank = "", None
    for k, names in enumerate(LAYERS):
        for prefix in names:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > len(best):
                best, rank = prefix, k
    assert rank is not None, f"{module}: in no layer; add it to LAYERS"
    return rank


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles: strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles():
    assert cycles(import_graph()) == []


def test_no_module_imports_a_higher_layer():
    graph = import_graph()
    upward = [(a, b) for a, deps in graph.items() for b in deps
              if layer(b) > layer(a) and not b.startswith(a + ".")]  # a package may import its own modules
    assert upward == []
