"""The architecture rules of ``docs/ARCHITECTURE.md`` (issue 14), checked on the source by ``ast``.

* one idea per module: no module of ``hierstl/`` is longer than :data:`MAX_LINES` lines;
* no private name crosses a module border: ``from x import _y`` is refused unless ``x._y`` is a
  (internal) module — what two modules share is public in a small internal module;
* imports go only downwards through the layers (:data:`LAYERS`); within a layer modules may
  import each other, except ``stl`` and ``sets``, which are each importable on their own.

The rules read the files, they do not import them (a violation cannot hide behind an import
error), and relative imports are resolved against the importing module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "hierstl"
MAX_LINES = 700

#: Top-level modules and subpackages of ``hierstl``, bottom layer first. The first layer holds
#: the leaf helpers (NumPy only); ``stl`` and ``sets`` are each importable on their own.
LAYERS: tuple[frozenset[str], ...] = (
    frozenset({"_validation", "_html", "errors", "isolation"}),
    frozenset({"stl", "sets"}),
    frozenset({"systems", "simulation", "relation", "interface", "design"}),
    frozenset({"ttlt"}),
    frozenset({"hierarchy", "milp"}),
    frozenset({"examples", "complexity"}),
    frozenset({"interop"}),
    frozenset({"plotting", "recording", "treeplot", "animation", "report", "campaign", "cli",
               "__main__"}),
)
#: The layer whose units may not import each other.
SEPARATE_LAYER = 1


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _dotted(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_module(dotted: str) -> bool:
    """``dotted`` names a module or package of the source tree."""
    base = PACKAGE.parent.joinpath(*dotted.split("."))
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def _imports(path: Path) -> list[tuple[int, str, str | None]]:
    """``(line, module, name)`` for every import of the file (``name`` None for ``import m``),
    relative imports resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = _dotted(path) if path.name == "__init__.py" else _dotted(path).rpartition(".")[0]
    out: list[tuple[int, str, str | None]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module or ""
            out += [(node.lineno, module, alias.name) for alias in node.names]
    return out


def _unit(dotted: str) -> str | None:
    """The top-level module or subpackage of ``hierstl`` that ``dotted`` belongs to."""
    parts = dotted.split(".")
    if parts[0] != "hierstl" or len(parts) < 2:
        return None
    return parts[1]


def _layer(unit: str) -> int | None:
    return next((i for i, layer in enumerate(LAYERS) if unit in layer), None)


MODULES = _modules()
IDS = [str(p.relative_to(PACKAGE.parent)) for p in MODULES]


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_module_is_small(path):
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, (f"{path.relative_to(PACKAGE.parent)} has {n} lines (> {MAX_LINES}): "
                            "split it by idea")


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_no_private_name_crosses_a_module_border(path):
    bad = [f"line {line}: from {module} import {name}"
           for line, module, name in _imports(path)
           if name is not None and name.startswith("_") and not name.startswith("__")
           and not _is_module(f"{module}.{name}")]
    assert not bad, (f"{path.relative_to(PACKAGE.parent)} imports private names (make what is "
                     "shared public in a small internal module): " + "; ".join(bad))


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_imports_go_downwards(path):
    me = _unit(_dotted(path))
    if me is None:  # hierstl/__init__.py: the package's public face re-exports every layer
        return
    mine = _layer(me)
    assert mine is not None, f"hierstl.{me} is in no layer: add it to LAYERS (and ARCHITECTURE.md)"
    bad = []
    for line, module, name in _imports(path):
        target = f"{module}.{name}" if name and _is_module(f"{module}.{name}") else module
        unit = _unit(target)
        if unit is None or unit == me:
            continue
        theirs = _layer(unit)
        if theirs is None or theirs > mine or (theirs == mine == SEPARATE_LAYER):
            bad.append(f"line {line}: hierstl.{me} (layer {mine}) imports {target} "
                       f"(layer {theirs})")
    assert not bad, "imports against the layers: " + "; ".join(bad)


def test_layers_cover_the_package():
    """Every top-level module and subpackage is in exactly one layer."""
    units = {_unit(_dotted(p)) for p in MODULES} - {None}
    placed = [u for layer in LAYERS for u in layer]
    assert len(placed) == len(set(placed))
    assert not units - set(placed), f"modules in no layer: {sorted(units - set(placed))}"
