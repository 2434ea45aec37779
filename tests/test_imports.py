"""The project's import graph has no cycle: each module can be read, and imported, on its own."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"crowdbench": "crowdbench", "crowdbench_planners": "planners"}  # name: folder


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg, folder in PACKAGES.items():
        for f in (ROOT / folder).rglob("*.py"):
            if "build" in f.relative_to(ROOT).parts:
                continue
            name = ".".join((pkg, *f.relative_to(ROOT / folder).with_suffix("").parts))
            mods[name.removesuffix(".__init__")] = f
    return mods


def _absolute(node: ast.ImportFrom, name: str, path: Path) -> str:
    """The module ``from ... import`` names, relative imports resolved from module ``name``."""
    if node.level == 0:
        return node.module or ""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for _ in range(node.level - 1):
        package = package.rpartition(".")[0]
    return f"{package}.{node.module}" if node.module else package


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports, at top level or inside a function.

    ``from pkg import sub`` of a submodule is an edge to ``pkg.sub``, not to ``pkg``'s
    ``__init__`` (which Python runs first whatever is imported from the package).
    """
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                module = _absolute(node, name, path)
                subs = [f"{module}.{a.name}" for a in node.names]
                subs = [s for s in subs if s in mods]
                targets = subs if len(subs) == len(node.names) else [module, *subs]
            else:
                continue
            graph[name] |= {t for t in targets if t in mods and t != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        found.append(sorted(comp))
    return found


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_among_the_project_modules():
    graph = import_graph()
    assert "crowdbench.runner" in graph and graph["crowdbench.ray_backend"]
    assert cycles(graph) == []


def test_the_core_imports_no_plugin():
    """``crowdbench`` works without its planners: a plugin the core cannot live without is none.

    The built-in planners are found through entry points (``crowdbench.planners``) and the
    trainable one's model through its ``learner`` attribute, both by name at run time.
    """
    graph = import_graph()
    assert "crowdbench_planners.intention_gru.training" in graph  # the walk sees the plugins
    # and their relative imports
    assert "crowdbench_planners.intention_gru.model" in graph["crowdbench_planners.intention_gru"]
    core = {m: deps for m, deps in graph.items() if m.split(".")[0] == "crowdbench"}
    uses = {
        m: sorted(d for d in deps if d.split(".")[0] == "crowdbench_planners")
        for m, deps in core.items()
    }
    assert {m: d for m, d in uses.items() if d} == {}


def test_nothing_imports_the_planners_folder_by_its_folder_name():
    """``planners/`` installs as ``crowdbench_planners``; ``import planners`` would load its
    files a second time, as other modules, in a checkout, and fail from a wheel."""
    offenders = []
    for folder in ("crowdbench", "planners", "tests", "bench", "training"):
        for f in (ROOT / folder).rglob("*.py"):
            if "build" in f.relative_to(ROOT).parts:
                continue
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    names = [node.module or ""]
                else:
                    continue
                offenders += [f"{f}: {n}" for n in names if n.split(".")[0] == "planners"]
    assert offenders == []
