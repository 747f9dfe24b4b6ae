"""The layers hold by contract (docs/architecture.md, "Layers").

Every import of ``src/maglevkit`` is read from the source, at module level and inside
functions alike: a layer may import only its own layer and the ones below it, and no two
modules may import each other, directly or through others.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

#: Each top-level module or subpackage of maglevkit and its layer, lowest first. A layer
#: imports only layers at or below its own.
LAYERS = {
    # The shared infrastructure: no physics, imported by everything.
    **dict.fromkeys(
        ("maglevkit", "errors", "validate", "units", "layout", "tomlfile", "atomic",
         "csvfile", "memory", "progress", "signals", "exits"),
        0,
    ),
    "magnetics": 1,
    "plant": 2,
    "control": 3,
    # The runners of a designed controller and what is made from it: the simulator, the
    # real-time loop, identification from logs, the C export and the firmware around it.
    **dict.fromkeys(("sim", "rt", "ident", "export", "firmware"), 4),
    "experiments": 5,
    "report": 6,
    "commands": 7,
    **dict.fromkeys(("cli", "__main__"), 8),
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted((SRC / "maglevkit").rglob("*.py"))}


def _resolve(name: str) -> str:
    """The module ``name`` is, or the package that holds it (``pkg.attr`` -> ``pkg``)."""
    while name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def imports(module: str) -> set[str]:
    """The maglevkit modules that ``module`` imports anywhere in its source."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            names = [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        found |= {_resolve(n) for n in names if n.split(".")[0] == "maglevkit"}
    return found - {module}


GRAPH = {m: imports(m) for m in MODULES}


def layer(module: str) -> int:
    """The layer of a maglevkit module (its top-level part of the package)."""
    parts = module.split(".")
    return LAYERS[parts[1] if len(parts) > 1 else parts[0]]


def test_every_module_has_a_layer():
    unplaced = {m for m in MODULES if (m.split(".") + [m])[1] not in LAYERS}
    assert not unplaced, f"give these a layer in LAYERS and docs/architecture.md: {unplaced}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_upward_import(module):
    upward = sorted(m for m in GRAPH[module] if layer(m) > layer(module))
    assert not upward, f"{module} (layer {layer(module)}) imports a layer above it: {upward}"


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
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


def test_no_import_circle():
    assert cycles(GRAPH) == []


def test_the_checks_catch_what_they_are_for():
    """An upward edge and a circle planted in a copy of the graph are both found."""
    assert layer("maglevkit.control.pd") > layer("maglevkit.plant.rig")
    planted = {m: set(e) for m, e in GRAPH.items()}
    planted["maglevkit.plant.rig"].add("maglevkit.experiments.paper")
    assert any(
        "maglevkit.plant.rig" in c and "maglevkit.experiments.paper" in c for c in cycles(planted)
    )
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert imports("maglevkit.experiments.robustness") >= {"maglevkit.sim", "maglevkit.plant"}


def function_imports(module: str) -> list[int]:
    """The line numbers of the imports inside functions of ``module``."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    return sorted(
        sub.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
        for sub in ast.walk(node)
        if isinstance(sub, ast.Import | ast.ImportFrom)
    )


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_at_module_level(module):
    """Imports are at module level; an import on use, for start-up time (the commands, the
    CLI, and the plant's compiled kernels, magnetics and splines, which building or printing
    a rig does without), is marked ``# lazy`` on the line above it or its group."""
    lines = MODULES[module].read_text(encoding="utf-8").splitlines()
    for n in function_imports(module):
        above = n - 1
        while above > 0 and lines[above - 1].lstrip().startswith(("from ", "import ")):
            above -= 1
        assert lines[above - 1].strip().startswith("# lazy"), f"{module}:{n} is not marked lazy"
