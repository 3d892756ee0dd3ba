"""``import hierstl``: the workflow in a few names, loaded lazily (issue 17 item 4)."""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hierstl


def test_every_name_of_the_face_is_the_object_of_its_module():
    for name, module_name in hierstl._FACE.items():
        module = importlib.import_module(module_name)
        assert getattr(hierstl, name) is getattr(module, name), name
    assert set(hierstl._FACE) <= set(dir(hierstl))
    assert hierstl.closed_loop is importlib.import_module("hierstl.hierarchy").closed_loop


def test_the_face_holds_the_workflow():
    assert {"parse", "ConcreteSystem", "AbstractSystem", "AffineDynamics", "Polytope",
            "design_interface", "check_relation", "initialize", "HierarchicalController",
            "closed_loop", "section5", "example41", "HierstlError"} <= set(hierstl._FACE)


def test_subpackages_load_on_first_use():
    assert hierstl.sets is importlib.import_module("hierstl.sets")
    assert hierstl.ttlt.TTLT is importlib.import_module("hierstl.ttlt").TTLT


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'clossed_loop'"):
        hierstl.clossed_loop  # noqa: B018
    assert not hasattr(hierstl, "_private_thing")


def test_import_hierstl_loads_no_module_of_the_library():
    code = ("import sys, hierstl; "
            "print(sorted(m for m in sys.modules if m.startswith('hierstl.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_the_docstring_workflow_runs():
    """The literal block of ``hierstl.__doc__`` is the face's tutorial: run it as written."""
    block = re.search(r"PEP 562\)::\n\n(.*?)\n\nThe public face", hierstl.__doc__, re.S)
    assert block is not None
    namespace: dict = {}
    exec(compile("\n".join(line[4:] for line in block.group(1).splitlines()), "doc", "exec"),
         namespace)
    assert str(namespace["report"].verdict) == "CERTIFIED"
    run = namespace["run"]
    assert run.concrete.rho.min() >= 0 and run.abstract.rho_eps >= 0
    assert run.concrete.max_error.max() <= 0.5
    assert namespace["scenario"].name


def test_star_import_gives_the_workflow():
    """``__all__`` is the face table's names, so ``from hierstl import *`` gives the workflow
    objects themselves and nothing of the root's own plumbing."""
    assert hierstl.__all__ == list(hierstl._FACE)
    namespace: dict = {}
    exec("from hierstl import *", namespace)
    names = {n for n in namespace if n != "__builtins__"}
    assert names == set(hierstl._FACE)
    assert namespace["closed_loop"] is importlib.import_module("hierstl.hierarchy").closed_loop


def _type_checking_imports(tree: ast.Module) -> dict[str, str]:
    """``name -> module`` of the ``from m import name`` statements under ``if TYPE_CHECKING:``."""
    out: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for stmt in ast.walk(node):
                if isinstance(stmt, ast.ImportFrom):
                    for alias in stmt.names:
                        out[alias.asname or alias.name] = stmt.module or ""
    return out


def test_the_type_checking_block_and_the_face_table_agree():
    """What static tools see (the ``TYPE_CHECKING`` imports) is what runs (the face table): the
    same names from the same modules."""
    tree = ast.parse(Path(hierstl.__file__).read_text(encoding="utf-8"))
    assert _type_checking_imports(tree) == hierstl._FACE


def test_the_agreement_rule_sees_a_difference():
    """The comparison itself, on a synthetic root: a missing name and a wrong module are seen."""
    tree = ast.parse("if TYPE_CHECKING:\n    from a import x\n    from b import y, z\n")
    assert _type_checking_imports(tree) == {"x": "a", "y": "b", "z": "b"}
    assert _type_checking_imports(tree) != {"x": "a", "y": "b"}
    assert _type_checking_imports(tree) != {"x": "a", "y": "b", "z": "c"}


def test_dir_lists_the_face_and_the_public_submodules_only():
    names = {n for n in dir(hierstl) if not n.startswith("_")}
    assert set(hierstl._FACE) <= names
    assert {"sets", "stl", "ttlt", "relation", "hierarchy", "examples"} <= names
    assert not names & {"Any", "TYPE_CHECKING", "importlib", "annotations"}
