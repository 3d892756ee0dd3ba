"""nbval's check of the stored outputs, on the notebooks the book build has just executed.

Each notebook runs once per ``make test``: the book build executes it (``execute_notebooks:
force``) and myst-nb writes the executed copy to ``book/_build/jupyter_execute/``. This test then
compares, cell by cell, the outputs of every cell tagged ``nbval-check-output`` in the stored
notebook (``book/<slug>.ipynb``) with the same cell of the executed copy, using nbval's own
comparison (:meth:`nbval.plugin.IPyNbCell.compare_outputs`, as ``pytest --nbval-lax`` runs it:
streams coalesced, images, metadata and execution counts not compared). So the book shows this
run's outputs, and a change of a checked number fails here as it failed under nbval.

A notebook that raises fails the book build itself (``allow_errors: false``); an executed copy
whose code cells differ from the stored notebook's (a stale build) fails here.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import nbformat
import pytest
from bookserve import REPO
from nbval.plugin import IPyNbCell, coalesce_streams, nocolors

BOOK = REPO / "book"
EXECUTED = BOOK / "_build" / "jupyter_execute"
CHECK_TAG = "nbval-check-output"
#: what nbval (lax mode, no nbdime) leaves out of the comparison: ``IPyNbFile.skip_compare``
SKIP_COMPARE = ("metadata", "traceback", "prompt_number", "output_type", "name",
                "execution_count", "application/vnd.jupyter.widget-view+json", "image/png",
                "image/jpeg")


class NbvalComparison:
    """nbval's ``compare_outputs`` and ``sanitize``, bound to a stand-in for a collected cell."""

    colors = nocolors
    compare_outputs = IPyNbCell.compare_outputs
    sanitize = IPyNbCell.sanitize

    def __init__(self) -> None:
        self.parent = SimpleNamespace(skip_compare=SKIP_COMPARE, sanitize_patterns={})
        self.comparison_traceback: list[str] = []

    def format_output_compare(self, key: str, left: Any, right: Any) -> None:
        left, right = str(left), str(right)
        first = next((i for i, (a, b) in enumerate(zip(left, right, strict=False))
                      if a != b),
                     min(len(left), len(right)))
        start = max(0, first - 120)
        self.comparison_traceback.append(
            f"mismatch {key!r} from character {first}:\n  stored:     …{left[start:first + 200]!r}"
            f"\n  this build: …{right[start:first + 200]!r}")


def stored_notebooks() -> list[Path]:
    return sorted(p for p in BOOK.rglob("*.ipynb")
                  if "_build" not in p.parts and ".ipynb_checkpoints" not in p.parts)


def _cells(path: Path) -> list[Any]:
    """The code cells as nbformat reads them (nbval compares NotebookNode outputs)."""
    with warnings.catch_warnings():  # the executed copies may lack cell ids (nbformat 4.4)
        warnings.simplefilter("ignore")
        notebook = nbformat.read(path, as_version=4)
    return [c for c in notebook.cells if c.cell_type == "code"]


def compare_notebook(stored: Path, executed: Path) -> list[str]:
    """Every mismatch of a tagged cell between the stored and the executed notebook."""
    ref, test = _cells(stored), _cells(executed)
    if len(ref) != len(test):
        return [f"{stored.name}: {len(ref)} code cells stored, {len(test)} executed"]
    problems = []
    for i, (r, t) in enumerate(zip(ref, test, strict=True)):
        if r.source != t.source:
            problems.append(f"{stored.name} code cell {i}: the executed source differs")
            continue
        if CHECK_TAG not in r.metadata.get("tags", []):
            continue
        comparison = NbvalComparison()
        # as IPyNbCell.runtest: both sides' streams coalesced, then compare_outputs(test, ref)
        if not comparison.compare_outputs(coalesce_streams(t.outputs),
                                          coalesce_streams(r.outputs)):
            problems.append(f"{stored.name} code cell {i}:\n"
                            + "\n".join(comparison.comparison_traceback))
    return problems


@pytest.mark.browser  # needs the built book: runs after `make book`
@pytest.mark.parametrize("stored", stored_notebooks(), ids=lambda p: p.stem)
def test_tagged_outputs_match_this_build(stored: Path, built_html: Path) -> None:
    executed = EXECUTED / stored.relative_to(BOOK)
    assert executed.is_file(), f"{executed} missing: the book build did not execute {stored.name}"
    problems = compare_notebook(stored, executed)
    assert not problems, "\n\n".join(problems)


def _notebook(tmp_path: Path, name: str, text: str, tags: list[str]) -> Path:
    cell = {"cell_type": "code", "execution_count": 1, "id": "c1", "metadata": {"tags": tags},
            "source": ["print(1)"],
            "outputs": [{"output_type": "stream", "name": "stdout", "text": [text]}]}
    path = tmp_path / name
    path.write_text(json.dumps({"cells": [cell], "metadata": {}, "nbformat": 4,
                                "nbformat_minor": 5}))
    return path


@pytest.mark.parametrize("tags, executed_text, bad", [
    ([CHECK_TAG], "1\n", False),
    ([CHECK_TAG], "2\n", True),
    (["nbval-ignore-output"], "2\n", False),
    ([], "2\n", False),
])
def test_comparison_is_nbvals(tmp_path, tags, executed_text, bad):
    stored = _notebook(tmp_path, "stored.ipynb", "1\n", tags)
    executed = _notebook(tmp_path, "executed.ipynb", executed_text, tags)
    assert bool(compare_notebook(stored, executed)) is bad
