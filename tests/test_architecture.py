"""The architecture rules of ``docs/ARCHITECTURE.md`` (issues 14 and 17), checked on the source by
``ast``.

* cohesion, not size: no function or method of ``hierstl/`` is longer than
  :data:`MAX_FUNCTION_LINES` lines (``def`` line to last line, docstring included); a module may be
  as long as its one idea needs;
* no private name crosses a module border: ``from x import _y`` is refused unless ``x._y`` is an
  internal module, and an internal module ``a.b._c`` is imported only from inside ``a.b``;
* no private *attribute* crosses a module border: ``obj._name`` where ``_name`` is defined by
  another module of ``hierstl`` (``self._x`` / ``cls._x`` inside a class of its own are fine);
* no module-level import cycle anywhere in ``hierstl``;
* imports go only downwards through the layers (:data:`LAYERS`); within a layer modules may
  import each other, except ``stl`` and ``sets``, which are each importable on their own; no
  module inside the package imports the public face (``from hierstl import <not a module>``);
* every exception and warning class is defined in ``hierstl/errors.py`` (:data:`ERRORS`), no
  other module lists one in its ``__all__`` (no re-export), and every file of the package, its
  tests and benchmarks imports them from ``hierstl.errors`` itself;
* every public module declares ``__all__``, a literal list of names the module defines or imports.

The rules read the files, they do not import them (a violation cannot hide behind an import
error), and relative imports are resolved against the importing module.
"""

from __future__ import annotations

import ast
import builtins
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "hierstl"
#: The longest a function or method may be, ``def`` line to last line, docstring included.
MAX_FUNCTION_LINES = 80

#: Top-level modules and subpackages of ``hierstl``, bottom layer first. The first layer holds
#: the leaf helpers (NumPy only); ``stl`` and ``sets`` are each importable on their own.
LAYERS: tuple[frozenset[str], ...] = (
    frozenset({"_validation", "_html", "_memo", "_docstrings", "errors", "isolation"}),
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
#: The one module that defines exceptions and warnings.
ERRORS = PACKAGE / "errors.py"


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


@cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _resolve(path: Path, node: ast.ImportFrom) -> str:
    """The absolute module of a ``from … import`` (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    package = _dotted(path) if path.name == "__init__.py" else _dotted(path).rpartition(".")[0]
    parts = package.split(".")
    base = ".".join(parts[: len(parts) - node.level + 1])
    return f"{base}.{node.module}" if node.module else base


def _imports(path: Path) -> list[tuple[int, str, str | None]]:
    """``(line, module, name)`` for every import of the file (``name`` None for ``import m``),
    relative imports resolved."""
    out: list[tuple[int, str, str | None]] = []
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = _resolve(path, node)
            out += [(node.lineno, module, alias.name) for alias in node.names]
    return out


def _target(module: str, name: str | None) -> str:
    """The module an import loads: ``from a import b`` loads ``a.b`` when that is a module."""
    return f"{module}.{name}" if name and _is_module(f"{module}.{name}") else module


def _is_private(name: str) -> bool:
    """``_x`` but not ``__x__`` nor an IPython display hook such as ``_repr_html_``."""
    return name.startswith("_") and not name.startswith("__") and not name.endswith("_")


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


# --- function length -------------------------------------------------------------------------

def _functions(node: ast.AST, prefix: str) -> Iterator[tuple[str, ast.FunctionDef]]:
    """``(qualified name, node)`` of every function and method below ``node``."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
            name = f"{prefix}.{child.name}"
            yield name, child
            yield from _functions(child, f"{name}.<locals>")
        elif isinstance(child, ast.ClassDef):
            yield from _functions(child, f"{prefix}.{child.name}")
        else:
            yield from _functions(child, prefix)


def _long_functions(path: Path) -> dict[str, int]:
    return {name: node.end_lineno - node.lineno + 1
            for name, node in _functions(_tree(path), _dotted(path))
            if node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES}


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_functions_are_short(path):
    long = _long_functions(path)
    assert not long, (f"{path.relative_to(PACKAGE.parent)}: functions over {MAX_FUNCTION_LINES} "
                      "lines (split them by idea): "
                      + "; ".join(f"{name} ({n} lines)" for name, n in long.items()))


def test_the_length_rule_sees_long_functions():
    """The rule itself: a method of 81 lines is found, one of 80 is not."""
    body = "\n".join(["        x = 0"] * 79)
    tree = ast.parse(f"class C:\n    def f(self):\n{body}\n        return x\n")
    lengths = {name: node.end_lineno - node.lineno + 1 for name, node in _functions(tree, "m")}
    assert lengths == {"m.C.f": MAX_FUNCTION_LINES + 1}
    tree = ast.parse("def g():\n" + "\n".join(["    x = 0"] * 79) + "\n")
    lengths = {name: node.end_lineno - node.lineno + 1 for name, node in _functions(tree, "m")}
    assert lengths == {"m.g": MAX_FUNCTION_LINES}


# --- private names and attributes ------------------------------------------------------------

@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_no_private_name_crosses_a_module_border(path):
    bad = [f"line {line}: from {module} import {name}"
           for line, module, name in _imports(path)
           if name is not None and _is_private(name) and not _is_module(f"{module}.{name}")]
    assert not bad, (f"{path.relative_to(PACKAGE.parent)} imports private names (make what is "
                     "shared public in a small internal module): " + "; ".join(bad))


def _private_module_imports(path: Path) -> list[tuple[int, str]]:
    """``(line, module)`` of every internal module ``a.b._c`` imported from outside ``a.b``."""
    me = _dotted(path)
    out = []
    for line, module, name in _imports(path):
        target = _target(module, name)
        parts = target.split(".")
        for i, part in enumerate(parts):
            if _is_private(part):
                owner = ".".join(parts[:i])
                if me != owner and not me.startswith(owner + "."):
                    out.append((line, target))
                break
    return out


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_internal_modules_stay_in_their_package(path):
    bad = [f"line {line}: imports {target}" for line, target in _private_module_imports(path)]
    assert not bad, (f"{path.relative_to(PACKAGE.parent)} imports another package's internal "
                     "module (give what it shares a public name): " + "; ".join(bad))


def _defined_private(tree: ast.Module) -> set[str]:
    """The private attribute names a module defines: private names at module level and in class
    bodies, ``self._x = …`` / ``cls._x = …``, ``object.__setattr__(self, "_x", …)``, slots."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            out.add(node.id)
        elif (isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store)
              and isinstance(node.value, ast.Name) and node.value.id in {"self", "cls"}):
            out.add(node.attr)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr in {"__setattr__", "setattr"} or isinstance(node, ast.Call)
              and isinstance(node.func, ast.Name) and node.func.id == "setattr"):
            out |= {a.value for a in node.args
                    if isinstance(a, ast.Constant) and isinstance(a.value, str)}
        elif isinstance(node, ast.alias):
            out.add((node.asname or node.name).split(".")[0])
    return {name for name in out if _is_private(name)}


@cache
def _definers() -> dict[str, frozenset[str]]:
    """Private attribute name → the modules of ``hierstl`` that define it."""
    out: dict[str, set[str]] = {}
    for path in MODULES:
        for name in _defined_private(_tree(path)):
            out.setdefault(name, set()).add(_dotted(path))
    return {name: frozenset(mods) for name, mods in out.items()}


def _foreign_names(tree: ast.Module) -> set[str]:
    """Names bound by importing (``import m``, ``from m import C``): a private attribute of
    one of them belongs to the imported module."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out |= {(a.asname or a.name).split(".")[0] for a in node.names}
    return out


def _own_receivers(func: ast.AST, classes: set[str]) -> set[str]:
    """Names in ``func`` that provably hold an object of a class of this module: a parameter
    annotated with one, a variable assigned ``C(…)``, ``C.make(…)``, ``type(self)(…)``,
    ``cls(…)`` or annotated ``C``, or a name checked by ``isinstance(name, C)``."""
    def of_here(expr: ast.AST | None) -> bool:
        if expr is None:
            return False
        if isinstance(expr, ast.Constant) and isinstance(expr.value, str):
            return expr.value in classes
        if isinstance(expr, ast.Name):
            return expr.id in classes or expr.id == "cls"
        if isinstance(expr, ast.Call):
            f = expr.func
            return (of_here(f) or (isinstance(f, ast.Attribute) and of_here(f.value))
                    or (isinstance(f, ast.Call) and isinstance(f.func, ast.Name)
                        and f.func.id == "type"))
        return False

    own: set[str] = set()
    if isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef)):
        args = func.args
        for a in [*args.posonlyargs, *args.args, *args.kwonlyargs]:
            if of_here(a.annotation):
                own.add(a.arg)
    for node in ast.walk(func):
        if isinstance(node, ast.Assign) and of_here(node.value):
            own |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
              and (of_here(node.annotation) or of_here(node.value))):
            own.add(node.target.id)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id == "isinstance" and len(node.args) == 2
              and isinstance(node.args[0], ast.Name) and of_here(node.args[1])):
            own.add(node.args[0].id)  # narrowed by isinstance(name, C)
    return own


def _private_attribute_reads(path: Path) -> list[tuple[int, str, str]]:
    """``(line, expression, attribute)`` of every ``obj._name`` in the file that reads another
    module's private attribute: ``_name`` is defined by another module of ``hierstl`` and
    ``obj`` is not provably this module's own object. Own objects: ``self`` / ``cls`` inside a
    class, ``type(self)`` / ``super()``, and — where ``_name`` is defined by this module too —
    any receiver that is not a name imported from elsewhere nor ``module.Class``, if ``_name``
    is defined by no other module; else only the names :func:`_own_receivers` proves."""
    me = _dotted(path)
    tree = _tree(path)
    foreign = _foreign_names(tree)
    classes = {n.name for n in ast.walk(tree) if isinstance(n, ast.ClassDef)}
    definers = _definers()
    out = []

    def visit(node: ast.AST, in_class: bool, own: set[str]) -> None:
        for child in ast.iter_child_nodes(node):
            inside = in_class or isinstance(child, ast.ClassDef)
            mine = own
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                mine = own | _own_receivers(child, classes)
            if isinstance(child, ast.Attribute) and _is_private(child.attr):
                owners = definers.get(child.attr, frozenset())
                v = child.value
                own_object = (
                    (in_class and isinstance(v, ast.Name) and v.id in {"self", "cls"})
                    or (isinstance(v, ast.Call) and isinstance(v.func, ast.Name)
                        and v.func.id in {"type", "super"}))
                if not own_object and owners - {me}:
                    if (me not in owners or (isinstance(v, ast.Name) and v.id in foreign)
                            or isinstance(v, ast.Attribute)
                            or not (isinstance(v, ast.Name) and v.id in mine)):
                        out.append((child.lineno, ast.unparse(child), child.attr))
            visit(child, inside, mine)

    visit(tree, False, set())
    return out


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_no_private_attribute_crosses_a_module_border(path):
    me = _dotted(path)
    definers = _definers()
    bad = [f"line {line}: {expr} ({attr} is defined in "
           f"{', '.join(sorted(definers[attr] - {me}))})"
           for line, expr, attr in _private_attribute_reads(path)]
    assert not bad, (f"{path.relative_to(PACKAGE.parent)} reads private attributes of other "
                     "modules (give them a public name): " + "; ".join(bad))


def test_the_attribute_rule_sees_crossings(tmp_path, monkeypatch):
    """The rule itself, on a two-module package: ``op._erosion`` read from another module is
    found even though the reader has an ``_erosion`` of its own; ``self._x`` and a module's own
    private helper are not."""
    pkg = tmp_path / "hierstl"
    (pkg / "sets").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sets" / "__init__.py").write_text("")
    (pkg / "sets" / "reach.py").write_text(
        "class Predecessor:\n    def __init__(self):\n        self._erosion = 1\n")
    (pkg / "online.py").write_text(
        "from hierstl.sets.reach import Predecessor\n"
        "def _helper():\n    return 1\n"
        "class Synth:\n"
        "    def __init__(self, op):\n"
        "        self._erosion = op._erosion\n"
        "        self._n = _helper() + Predecessor._erosion\n"
        "    def size(self):\n        return self._erosion + self._n\n")
    monkeypatch.setitem(globals(), "PACKAGE", pkg)
    monkeypatch.setitem(globals(), "MODULES", sorted(pkg.rglob("*.py")))
    _definers.cache_clear()
    try:
        reads = _private_attribute_reads(pkg / "online.py")
        assert [(line, expr) for line, expr, _ in reads] == [
            (6, "op._erosion"), (7, "Predecessor._erosion")]
        assert _private_attribute_reads(pkg / "sets" / "reach.py") == []
    finally:
        _definers.cache_clear()


# --- import cycles ---------------------------------------------------------------------------

def _module_level_imports(path: Path) -> Iterator[tuple[int, str]]:
    """``(line, module)`` of the imports run when the module is imported: not those inside a
    function nor under ``if TYPE_CHECKING:``."""
    def walk(node: ast.AST) -> Iterator[ast.AST]:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                continue
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                yield from (n for s in child.orelse for n in [s, *walk(s)])
                continue
            yield child
            yield from walk(child)

    for node in walk(_tree(path)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            module = _resolve(path, node)
            for alias in node.names:
                yield node.lineno, _target(module, alias.name)


def _import_graph() -> dict[str, dict[str, int]]:
    """Module → {imported module of hierstl: line} over the module-level imports."""
    graph: dict[str, dict[str, int]] = {}
    for path in MODULES:
        edges = graph.setdefault(_dotted(path), {})
        for line, target in _module_level_imports(path):
            if target.split(".")[0] == "hierstl" and _is_module(target):
                edges.setdefault(target, line)
    return graph


def _cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """One cycle per strongly connected component with more than one module (or a self-loop),
    found by Tarjan's algorithm; each cycle is returned as the path ``a → … → a``."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []

    def strongconnect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, {}):
                components.append(comp)

    for v in sorted(graph):
        if v not in index:
            strongconnect(v)
    cycles = []
    for comp in components:
        start = min(comp)
        path, seen = [start], {start}
        while True:  # follow edges inside the component until we come back
            nxt = sorted(w for w in graph[path[-1]] if w in comp)
            back = [w for w in nxt if w == start]
            if back and len(path) > 1 or path[-1] in graph[path[-1]]:
                path.append(start)
                break
            fresh = [w for w in nxt if w not in seen]
            step = fresh[0] if fresh else next(w for w in nxt)
            if step in seen:
                path = path[path.index(step):] + [step]
                break
            path.append(step)
            seen.add(step)
        cycles.append(path)
    return cycles


def test_no_import_cycle():
    graph = _import_graph()
    cycles = _cycles(graph)
    described = ["  " + c[0] + "".join(f" →(its line {graph[a][b]}) {b}"
                                       for a, b in zip(c, c[1:], strict=False)) for c in cycles]
    assert not cycles, "module-level import cycles in hierstl:\n" + "\n".join(described)


def test_the_cycle_rule_finds_cycles():
    graph = {"a": {"b": 1}, "b": {"c": 2}, "c": {"a": 3, "d": 4}, "d": {}, "e": {"e": 5}}
    assert sorted(map(tuple, _cycles(graph))) == [("a", "b", "c", "a"), ("e", "e")]
    assert _cycles({"a": {"b": 1}, "b": {}}) == []


# --- layers ----------------------------------------------------------------------------------

@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_imports_go_downwards(path):
    me = _unit(_dotted(path))
    if me is None:  # hierstl/__init__.py: the public face; see test_the_public_face_is_lazy
        return
    mine = _layer(me)
    assert mine is not None, f"hierstl.{me} is in no layer: add it to LAYERS (and ARCHITECTURE.md)"
    bad = []
    for line, module, name in _imports(path):
        target = _target(module, name)
        if target == "hierstl" and name is not None:
            bad.append(f"line {line}: imports {name!r} from the public face hierstl (import it "
                       "from the module that defines it)")
            continue
        unit = _unit(target)
        if unit is None or unit == me:
            continue
        theirs = _layer(unit)
        if theirs is None or theirs > mine or (theirs == mine == SEPARATE_LAYER):
            bad.append(f"line {line}: hierstl.{me} (layer {mine}) imports {target} "
                       f"(layer {theirs})")
    assert not bad, "imports against the layers: " + "; ".join(bad)


def test_the_public_face_is_lazy():
    """``hierstl/__init__.py`` imports no module of hierstl when it runs (the names of the public
    face load on first use, PEP 562), so ``import hierstl`` is cheap and the root takes part in
    no cycle and no layer."""
    eager = [f"line {line}: {target}" for line, target in _module_level_imports(PACKAGE /
                                                                             "__init__.py")
             if target.split(".")[0] == "hierstl"]
    assert not eager, "hierstl/__init__.py imports at module level: " + "; ".join(eager)


def test_layers_cover_the_package():
    """Every top-level module and subpackage is in exactly one layer."""
    units = {_unit(_dotted(p)) for p in MODULES} - {None}
    placed = [u for layer in LAYERS for u in layer]
    assert len(placed) == len(set(placed))
    assert not units - set(placed), f"modules in no layer: {sorted(units - set(placed))}"


# --- exceptions ------------------------------------------------------------------------------

#: The builtin exception and warning classes, by name.
BUILTIN_EXCEPTIONS = frozenset(name for name, obj in vars(builtins).items()
                               if isinstance(obj, type) and issubclass(obj, BaseException))


def _base_name(node: ast.expr) -> str | None:
    """``Name`` of a base class written ``Name`` or ``module.Name``."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def _exception_classes(trees: dict[str, ast.Module]) -> dict[str, list[tuple[int, str]]]:
    """``file -> [(line, class)]`` of every class that derives, directly or through other classes
    of ``trees``, from a builtin exception or warning (bases compared by name)."""
    classes = [(file, node) for file, tree in trees.items() for node in ast.walk(tree)
               if isinstance(node, ast.ClassDef)]
    known = set(BUILTIN_EXCEPTIONS)
    grew = True
    while grew:  # a class deriving from an exception class found so far is one too
        grew = False
        for _, node in classes:
            if node.name not in known and any(_base_name(b) in known for b in node.bases):
                known.add(node.name)
                grew = True
    found: dict[str, list[tuple[int, str]]] = {}
    for file, node in classes:
        if any(_base_name(b) in known for b in node.bases):
            found.setdefault(file, []).append((node.lineno, node.name))
    return found


def _reexported_errors(tree: ast.Module) -> list[str]:
    """Names a module imports from ``hierstl.errors`` and lists in its ``__all__``."""
    imported = {alias.asname or alias.name for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and node.module == "hierstl.errors"
                for alias in node.names}
    listed: set[str] = set()
    for node in tree.body:
        if (isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                 for t in node.targets)
                and isinstance(node.value, (ast.List, ast.Tuple))):
            listed |= {e.value for e in node.value.elts if isinstance(e, ast.Constant)}
    return sorted(imported & listed)


def test_every_exception_is_defined_in_errors():
    trees = {str(p.relative_to(PACKAGE.parent)): _tree(p) for p in MODULES}
    found = _exception_classes(trees)
    assert found.get(str(ERRORS.relative_to(PACKAGE.parent))), "hierstl/errors.py defines none"
    outside = [f"{file}:{line} class {name}" for file, classes in sorted(found.items())
               if file != str(ERRORS.relative_to(PACKAGE.parent)) for line, name in classes]
    assert not outside, ("exception classes outside hierstl/errors.py (define them there, at "
                         "the end): " + "; ".join(outside))


@pytest.mark.parametrize("path", MODULES, ids=IDS)
def test_no_module_reexports_an_error(path):
    again = _reexported_errors(_tree(path))
    assert not again, (f"{path.relative_to(PACKAGE.parent)} lists error classes of hierstl.errors "
                       f"in its __all__ (import them from hierstl.errors instead): {again}")


def _error_names() -> frozenset[str]:
    """The classes ``hierstl/errors.py`` defines."""
    return frozenset(name for _, name in _exception_classes({"errors": _tree(ERRORS)})["errors"])


def _errors_imported_elsewhere(tree: ast.Module, errors: frozenset[str],
                               package: str = "hierstl") -> list[str]:
    """``from m import E`` of an error class ``E`` from a hierstl module ``m`` other than
    ``hierstl.errors`` (a relative import resolved against ``package``, the importing file's)."""
    bad = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        module = node.module or ""
        if node.level:
            parts = package.split(".")
            base = ".".join(parts[: len(parts) - node.level + 1])
            module = f"{base}.{module}" if module else base
        if module.split(".")[0] != "hierstl" or module == "hierstl.errors":
            continue
        bad += [f"line {node.lineno}: from {'.' * node.level}{node.module or ''} import {a.name}"
                for a in node.names if a.name in errors]
    return bad


SOURCES = sorted({*MODULES, *(PACKAGE.parent / "tests").rglob("*.py"),
                  *(PACKAGE.parent / "benchmarks").rglob("*.py")})


def test_errors_are_imported_from_errors():
    errors = _error_names()
    assert {"HierstlError", "ParseError", "TreeTooLargeError"} <= errors
    bad = {}
    for p in SOURCES:
        inside = PACKAGE in p.parents
        package = (_dotted(p) if p.name == "__init__.py" else _dotted(p).rpartition(".")[0]) \
            if inside else "tests"
        found = _errors_imported_elsewhere(_tree(p), errors, package)
        if found:
            bad[str(p.relative_to(PACKAGE.parent))] = found
    assert not bad, f"error classes imported through another module (use hierstl.errors): {bad}"


def test_the_exception_rules_see_violations():
    """The rules themselves: a class deriving from a builtin exception, from ``module.Error``
    or, through another class, from an exception is found; a plain class is not; a re-export
    in ``__all__`` is found, a mere import is not."""
    trees = {"a.py": ast.parse("class A(ValueError):\n    pass\n"
                               "class B(A, object):\n    pass\n"
                               "class Plain:\n    pass\n"),
             "b.py": ast.parse("import a\nclass C(a.B):\n    pass\n"
                               "class W(UserWarning):\n    pass\n"
                               "class D(Plain):\n    pass\n")}
    assert _exception_classes(trees) == {"a.py": [(1, "A"), (3, "B")],
                                         "b.py": [(2, "C"), (4, "W")]}
    tree = ast.parse("from hierstl.errors import GridError, ParseError\n"
                     "__all__ = ['GridError', 'run']\n")
    assert _reexported_errors(tree) == ["GridError"]
    assert _reexported_errors(ast.parse("from hierstl.errors import GridError\n")) == []
    errors = frozenset({"GridError"})
    source = ast.parse("from hierstl.ttlt import GridError\nfrom .x import GridError\n"
                       "from hierstl.errors import GridError\nfrom ..errors import GridError\n"
                       "from other import GridError\n")
    assert _errors_imported_elsewhere(source, errors, "hierstl.ttlt") == [
        "line 1: from hierstl.ttlt import GridError", "line 2: from .x import GridError"]


# --- __all__ ---------------------------------------------------------------------------------

PUBLIC = [p for p in MODULES
          if not any(part.startswith("_") for part in p.relative_to(PACKAGE).parts[:-1])
          and (p.name == "__init__.py" or not p.name.startswith("_"))]


def _all_problems(tree: ast.Module) -> list[str]:
    """What is wrong with a module's ``__all__``: missing, not a literal list of strings, or
    naming something the module neither defines nor imports."""
    known: set[str] = set()
    declared: list[str] | None = None
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            known.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            known |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            known.add(node.id)
    for node in tree.body:
        target = node.targets[0] if isinstance(node, ast.Assign) and len(node.targets) == 1 \
            else None
        if isinstance(target, ast.Name) and target.id == "__all__":
            value = node.value
            if not (isinstance(value, ast.List | ast.Tuple)
                    and all(isinstance(e, ast.Constant) and isinstance(e.value, str)
                            for e in value.elts)):
                if ast.unparse(value) == "list(_FACE)":  # the root: built from its face table
                    return []
                return ["__all__ is not a literal list of names"]
            declared = [e.value for e in value.elts]
    if declared is None:
        return ["no __all__"]
    return [f"__all__ names {n!r}, which the module neither defines nor imports"
            for n in declared if n not in known]


@pytest.mark.parametrize("path", PUBLIC, ids=[str(p.relative_to(PACKAGE.parent)) for p in PUBLIC])
def test_every_public_module_declares_all(path):
    problems = _all_problems(_tree(path))
    assert not problems, f"{path.relative_to(PACKAGE.parent)}: " + "; ".join(problems)


def test_the_all_rule_sees_violations():
    """The rule itself: a module without ``__all__``, with a computed one, or naming what it does
    not have is refused; one listing its own and imported names passes."""
    assert _all_problems(ast.parse("def f():\n    pass\n")) == ["no __all__"]
    assert _all_problems(ast.parse("__all__ = names()\n")) == [
        "__all__ is not a literal list of names"]
    assert _all_problems(ast.parse("from m import g\n__all__ = ['f', 'g']\n")) == [
        "__all__ names 'f', which the module neither defines nor imports"]
    ok = "from m import g\nX = 1\nclass C:\n    pass\n__all__ = ['C', 'X', 'g']\n"
    assert _all_problems(ast.parse(ok)) == []
