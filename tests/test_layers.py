"""The package's import structure: no import circle between modules, and every import points down the
layers (foundation <- compiled kernels, wheel-rail geometry <- models <- figures, runners <- engines
<- studies and reports <- CLI).

Imports are read from the source (every ``import`` statement, including those inside functions,
which hide a circle from the interpreter but not from a reader), so the test needs no import of
railhopf and fails on the line that breaks the rule.
"""

from __future__ import annotations

import ast
from pathlib import Path

import railhopf

ROOT = Path(railhopf.__file__).parent

# lowest first; a module may import its own layer or any below it
LAYERS = (
    {"_version", "_aliases", "errors", "units", "results", "io"},
    {"compiled", "wheelrail"},
    {"models"},
    {"plotting", "execution"},
    {"linear", "simulation", "continuation", "sweep", "averaging", "engines"},
    {"attractors", "sensitivity", "studies", "uncertainty", "report"},
    {"cli", "__main__", "__init__"},
)


def _modules() -> dict[str, tuple[Path, list[str]]]:
    mods = {}
    for path in ROOT.rglob("*.py"):
        parts = ["railhopf", *path.relative_to(ROOT).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
            package = parts
        else:
            package = parts[:-1]
        mods[".".join(parts)] = (path, package)
    return mods


def import_graph() -> dict[str, dict[str, int]]:
    """{module: {imported module: line}} over railhopf's own modules."""
    mods = _modules()
    graph: dict[str, dict[str, int]] = {m: {} for m in mods}
    for name, (path, package) in mods.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[: len(package) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods]
                others = len(subs) < len(node.names)
                for t in subs + ([target] if others and target in mods else []):
                    if t != name:
                        graph[name].setdefault(t, node.lineno)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in mods and a.name != name:
                        graph[name].setdefault(a.name, node.lineno)
    return graph


def _unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _layer(unit: str) -> int:
    for k, members in enumerate(LAYERS):
        if unit in members:
            return k
    raise AssertionError(f"railhopf.{unit} is in no layer of tests/test_layers.py: add it where it belongs")


def _circles(graph) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(graph[root]))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(graph[w])))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def _without_ancestors(graph):
    # `from . import x` inside a package reads the package's __init__, which is not a circle
    return {m: {t: n for t, n in ts.items() if not m.startswith(t + ".")} for m, ts in graph.items()}


def test_no_import_circle():
    assert _circles(_without_ancestors(import_graph())) == []


def test_imports_point_down_the_layers():
    wrong = []
    for m, targets in import_graph().items():
        for t, line in targets.items():
            if m.startswith(t + "."):
                wrong.append(f"{m}:{line} imports its own package root {t} (import the module it needs)")
            elif _layer(_unit(m)) < _layer(_unit(t)):
                wrong.append(f"{m}:{line} imports {t}, a higher layer")
    assert wrong == []


def test_the_checks_see_a_circle_and_an_upward_import():
    graph = {"a": {"b": 1}, "b": {"c": 2}, "c": {"a": 3}, "d": {"a": 4}}
    assert _circles(graph) == [["a", "b", "c"]]
    assert _layer("cli") > _layer("models") > _layer("compiled")
    # the graph reader finds function-local imports (the interface's use of the compiled engine)
    assert "railhopf.compiled.engines" in import_graph()["railhopf.models.interface"]
