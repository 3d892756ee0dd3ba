"""The layout rules of docs/ARCHITECTURE.md, checked on the source.

* the set layer is importable on its own (it loads nothing of hierstl above it);
* every ``hierstl.…`` module named in docs/ARCHITECTURE.md exists;
* each module of :mod:`hierstl.relation` that checks a definition names it in its docstring.

Function length, private names and attributes, import cycles and the direction of imports:
``tests/test_architecture.py``.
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
def test_the_set_layer_imports_nothing_above_it():
    code = ("import sys, hierstl.sets, hierstl.sets.affine, hierstl.sets.queries;"
            "print(sorted(m for m in sys.modules if m.startswith('hierstl')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT).stdout
    loaded = ast.literal_eval(out.strip())
    outside = [m for m in loaded if m not in ("hierstl", "hierstl._validation", "hierstl.errors")
               and not m.startswith("hierstl.sets")]
    assert not outside, outside


def test_every_module_named_in_the_architecture_exists():
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    names = set(re.findall(r"`(hierstl(?:\.[A-Za-z_][A-Za-z0-9_]*)+)", text))
    names |= {f"hierstl.relation.{m}" for m in re.findall(r"`relation\.([a-z_0-9]+)`", text)}
    assert len(names) > 20
    for name in sorted(names):
        parts = name.split(".")
        for cut in range(len(parts), 0, -1):  # a module, or an attribute of one (or of the root)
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


def _outside_paths(text: str) -> list[str]:
    """Absolute paths of this machine a text cites (``/work/…``, ``/home/…``, ``/tmp/…``)."""
    return re.findall(r"(?<![\w.])/(?:work|home|tmp|Users)/[\w./-]+", text)


def test_the_source_cites_only_paths_of_the_repository():
    """A docstring that cites a file outside the repository points a reader at nothing: the
    tTLT's construction is told in ``docs/ttlt.md``, cited by its path in the repository."""
    cited = {str(p.relative_to(ROOT)): _outside_paths(p.read_text(encoding="utf-8"))
             for p in sorted((ROOT / "hierstl").rglob("*.py"))}
    assert not {k: v for k, v in cited.items() if v}
    assert _outside_paths("see ``/work/shared/notes/ttlt.md``") == ["/work/shared/notes/ttlt.md"]
    assert _outside_paths("see ``docs/ttlt.md`` and a/work/b") == []
