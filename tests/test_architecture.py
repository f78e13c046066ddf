"""The house in layers: every import of the package runs downward, and only the CLI speaks typer/rich.

Layers, lowest first (a module may import its own layer and any lower one):

    0  base        errors, units, spec, files, version, formats
    0  mechanics   pure physics: numpy and scipy only, and nothing else of the project
    1  effects
    2  model
    3  studies
    4  fitting
    5  io
    6  reporting
    7  cli

The package root (``bearingtrade/__init__.py``, ``__main__.py``) is the public facade and may import
any layer, lazily where it is heavy. The test reads the source with ``ast`` (imports inside functions
included), so it fails the moment someone crosses a layer, before any behaviour changes.
"""
import ast
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).parents[1] / "bearingtrade"
LAYERS = {"errors": 0, "units": 0, "spec": 0, "files": 0, "version": 0, "formats": 0, "mechanics": 0, "effects": 1, "model": 2, "studies": 3,
          "fitting": 4, "io": 5, "reporting": 6, "cli": 7}
STDLIB = set(sys.stdlib_module_names)
PHYSICS_THIRD_PARTY = {"numpy", "scipy"}
UI_PACKAGES = {"typer", "rich", "click"}


def modules():
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG)
        parts = rel.with_suffix("").parts
        if parts[0] in ("__init__", "__main__"):
            continue
        yield path, parts


def imports(path: Path, parts: tuple[str, ...]):
    """(absolute module name, line) of every import in the file, relative ones resolved."""
    tree = ast.parse(path.read_text(), str(path))
    package = ["bearingtrade", *parts[:-1]] if parts[-1] != "__init__" else ["bearingtrade", *parts[:-1]]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:  # from . import x, y: each name may be a module
                    for a in node.names:
                        yield f"{mod}.{a.name}", node.lineno
                    continue
                yield mod, node.lineno
            else:
                yield node.module, node.lineno


def layer_of(name: str):
    parts = name.split(".")
    if parts[0] != "bearingtrade":
        return None
    if len(parts) == 1:
        return "root"
    return parts[1]


ALL = list(modules())


@pytest.mark.parametrize("path, parts", ALL, ids=["/".join(p) for _, p in ALL])
def test_imports_run_downward(path, parts):
    # fails if a module imports a higher layer (an upward arrow) or the package facade
    own = parts[0]
    assert own in LAYERS, f"{path}: module outside the known layers; add its folder to LAYERS"
    for name, line in imports(path, parts):
        target = layer_of(name)
        if target is None:
            continue
        assert target != "root", f"{path}:{line} imports the package facade bearingtrade; import the layer module"
        assert target in LAYERS, f"{path}:{line} imports {name}, which is in no layer"
        assert LAYERS[target] <= LAYERS[own] or target == own, \
            f"{path}:{line} ({own}, layer {LAYERS[own]}) imports {name} ({target}, layer {LAYERS[target]}): upward"


@pytest.mark.parametrize("path, parts", [(p, q) for p, q in ALL if q[0] == "mechanics"],
                         ids=["/".join(q) for _, q in ALL if q[0] == "mechanics"])
def test_physics_imports_numpy_and_scipy_only(path, parts):
    # fails if the physics layer depends on anything but numpy, scipy, the standard library and itself
    for name, line in imports(path, parts):
        top = name.split(".")[0]
        if top == "bearingtrade":
            assert layer_of(name) == "mechanics", f"{path}:{line} imports {name}: physics may only import physics"
        else:
            assert top in STDLIB or top in PHYSICS_THIRD_PARTY or top == "__future__", \
                f"{path}:{line} imports {name}: the physics layer imports numpy and scipy only"


@pytest.mark.parametrize("path, parts", [(p, q) for p, q in ALL if q[0] != "cli"],
                         ids=["/".join(q) for _, q in ALL if q[0] != "cli"])
def test_nothing_below_the_cli_imports_typer_or_rich(path, parts):
    for name, line in imports(path, parts):
        assert name.split(".")[0] not in UI_PACKAGES, f"{path}:{line} imports {name}: only bearingtrade/cli may"


def test_the_checker_can_fail(tmp_path):
    # an upward import written into a physics module is caught (proves the parser resolves relative imports)
    bad = tmp_path / "bad.py"
    bad.write_text("from ...model import evaluate\nimport typer\n")
    found = {layer_of(n) for n, _ in imports(bad, ("mechanics", "sub", "bad"))}
    assert "model" in found


def module_name(parts: tuple[str, ...]) -> str:
    names = ["bearingtrade", *parts]
    return ".".join(names[:-1] if names[-1] == "__init__" else names)


def import_graph() -> dict[str, set[str]]:
    """Every module of the package (root and sub-package ``__init__`` included) and the package modules it
    imports, at any depth of the file (imports inside functions count: a lazy import does not mend a circle).
    ``from a import b`` is an edge to ``a.b`` when that is a module, else to ``a``."""
    files = [(p, p.relative_to(PKG).with_suffix("").parts) for p in sorted(PKG.rglob("*.py"))]
    names = {module_name(parts) for _, parts in files}
    graph: dict[str, set[str]] = {}
    for path, parts in files:
        own = module_name(parts)
        out = graph.setdefault(own, set())
        tree = ast.parse(path.read_text(), str(path))
        for name, _ in imports(path, parts):
            if name in names and name != own:
                out.add(name)
        for node in ast.walk(tree):  # from pkg import submodule
            if isinstance(node, ast.ImportFrom) and node.module:
                base = (".".join(["bearingtrade", *parts[:-1]][: len(parts) - node.level + 1] + [node.module])
                        if node.level else node.module)
                for a in node.names:
                    if f"{base}.{a.name}" in names and f"{base}.{a.name}" != own:
                        out.discard(base)
                        out.add(f"{base}.{a.name}")
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted: the import circles."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph) + 100))

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_circle():
    # No two modules of the package import each other, directly or around a loop, not even lazily inside a
    # function (circles are mended by moving the shared part down). A failure names the modules of each circle.
    graph = import_graph()
    assert "bearingtrade.fitting.rig.problem" in graph["bearingtrade.fitting.factory"]
    assert circles(graph) == []


def test_the_circle_finder_can_fail():
    # a planted loop a -> b -> c -> a and a self-contained tail d -> a are told apart
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []
