"""The layout rules of docs/ARCHITECTURE.md, checked on the source.

* the set layer is importable on its own (it loads nothing of hierstl above it);
* every ``hierstl.…`` module named in docs/ARCHITECTURE.md exists;
* each module of :mod:`hierstl.relation` that checks a definition names it in its docstring;
* the modules of the systems, relations, hierarchy and application layers (all but ``ttlt``,
  ``milp``, the set layer, plotting and recording, which other work reshapes) hold at most ~700
  lines and import no private name from another module.
"""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "hierstl"
CHECKED = sorted(
    [*PACKAGE.glob("relation/*.py"), *PACKAGE.glob("examples/*.py"),
     *(PACKAGE / name for name in ("_validation.py", "_html.py", "simulation.py", "systems.py",
                                   "interface.py", "design.py", "hierarchy.py", "complexity.py",
                                   "cli.py", "__init__.py")),
     PACKAGE / "sets" / "affine.py", PACKAGE / "sets" / "queries.py",
     PACKAGE / "sets" / "reach.py"]
)


def test_the_set_layer_imports_nothing_above_it():
    code = ("import sys, hierstl.sets, hierstl.sets.affine, hierstl.sets.queries;"
            "print(sorted(m for m in sys.modules if m.startswith('hierstl')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT).stdout
    loaded = ast.literal_eval(out.strip())
    outside = [m for m in loaded if m not in ("hierstl", "hierstl._validation")
               and not m.startswith("hierstl.sets")]
    assert not outside, outside


def test_every_module_named_in_the_architecture_exists():
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    names = set(re.findall(r"`(hierstl(?:\.[A-Za-z_][A-Za-z0-9_]*)+)", text))
    names |= {f"hierstl.relation.{m}" for m in re.findall(r"`relation\.([a-z_0-9]+)`", text)}
    assert len(names) > 20
    for name in sorted(names):
        parts = name.split(".")
        for cut in range(len(parts), 1, -1):  # a module, or an attribute of one
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
            except ModuleNotFoundError:
                continue
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
            break
        else:
            pytest.fail(f"{name} (docs/ARCHITECTURE.md) does not exist")


@pytest.mark.parametrize(("module", "cites"), [
    ("admissibility", "Definition 3.1"),
    ("simulation_function", "Definition 3.2"),
    ("simulation_relation", "Definition 3.3"),
    ("theorem31", "Theorem 3.1"),
])
def test_each_relation_module_cites_its_definition(module, cites):
    doc = importlib.import_module(f"hierstl.relation.{module}").__doc__
    assert doc.lstrip().startswith(cites)


@pytest.mark.parametrize("path", CHECKED, ids=lambda p: str(p.relative_to(ROOT)))
def test_module_size_and_no_private_imports(path):
    source = path.read_text()
    assert source.count("\n") <= 720, f"{path.name}: {source.count(chr(10))} lines"
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module != "__future__":
            private = [a.name for a in node.names if a.name.startswith("_")]
            assert not private, f"{path.name} imports {private} from {node.module}"
            assert not any(part.startswith("_") and part not in ("_validation", "_html")
                           for part in (node.module or "").split(".")), node.module
