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
