"""Sphinx extension for the book's API pages: formulas typeset, and an "At a glance" table.

* The library's docstrings write formulas in plain text for ``help()`` readers (``S^{Σ′}_{φ^ε}``,
  ``ρ^φ(y)``, ``max_{w∈W}``). On the API pages a reader would see that TeX-like source, so each
  whitespace-delimited word with a ``^``, a ``_{`` or a ``_`` before a Greek letter is turned
  into inline math (``:math:``), which MathJax typesets (it reads the Unicode letters as they
  are); so is an inline literal that is such a formula (````max_{w∈W} ‖w‖````, no quotes).
  Other literals, roles, doctest lines and literal blocks are left alone.
* ``.. hierstl-glance::`` lists objects, one per line, as a two-column table: a link to the
  object and the first paragraph of its docstring (not autosummary's "first sentence", which
  cuts ``"Fig. 1: the workspace …"`` to ``"Fig."``).
"""

from __future__ import annotations

import importlib
import inspect
import re
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

#: a word that is plain-text math
TRIGGER = re.compile(r"\^|_\{|_[\u0370-\u03FF]")
#: what is never touched: inline literals, roles (``:func:`x```), interpreted text, links
PROTECTED = re.compile(r"(``.+?``|:[\w:-]+:`[^`]*`|`[^`]*`_{0,2})")
OPEN, CLOSE = "([{", ")]}"


def _balance(text: str, bracket: str) -> int:
    """Opening minus closing brackets of the kind of ``bracket`` in ``text``."""
    i = (OPEN + CLOSE).index(bracket) % 3
    return text.count(OPEN[i]) - text.count(CLOSE[i])


def _math_word(word: str) -> str:
    """``(ρ^φ(y)),`` → ``(:math:`ρ^φ(y)`),`` — unbalanced outer brackets and punctuation stay."""
    lead, core, trail = "", word, ""
    while core and (core[0] in "\"'“‘" or core[0] in OPEN and _balance(core, core[0]) > 0):
        lead, core = lead + core[0], core[1:]
    while core and (core[-1] in ",.;:!?\"'”’"
                    or core[-1] in CLOSE and _balance(core, core[-1]) < 0):
        core, trail = core[:-1], core[-1] + trail
    if not core or not TRIGGER.search(core) or "`" in core:
        return word
    return f"{lead}:math:`{core}`{trail}"


def typeset_plain_math(text: str) -> str:
    """Wrap every plain-text formula word of one line of reST in ``:math:``.

    Parameters
    ----------
    text : str
        One line of a docstring (reST).

    Returns
    -------
    str
        The line with formula words as inline math; everything else unchanged.
    """
    out = []
    for i, segment in enumerate(PROTECTED.split(text)):
        if i % 2:  # a protected span: only a literal that is a formula becomes math
            formula = segment[2:-2] if segment.startswith("``") else ""
            if formula and TRIGGER.search(formula) and not set(formula) & set("\"'`\\"):
                segment = f":math:`{formula}`"
            out.append(segment)
            continue
        parts = re.split(r"(\s+)", segment)
        j, words = 0, []
        while j < len(parts):
            word = parts[j]
            # a brace group with spaces inside ("φ^{ε + δ}") is one formula
            while TRIGGER.search(word) and word.count("{") > word.count("}") and j + 2 < len(parts):
                word += parts[j + 1] + parts[j + 2]
                j += 2
            words.append(_math_word(word) if word and not word.isspace() else word)
            j += 1
        out.append("".join(words))
    return "".join(out)


def _process_docstring(app: Any, what: str, name: str, obj: Any, options: Any,
                       lines: list[str]) -> None:
    literal_indent: int | None = None
    previous = ""
    for k, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if line.strip() and indent <= literal_indent:
                literal_indent = None
            else:
                continue
        if line.strip() and (line.lstrip().startswith((">>>", "...", ".. ")) or
                             line.strip().startswith("$")):
            previous = line
            continue
        if previous.rstrip().endswith("::") and not line.strip():
            literal_indent = len(previous) - len(previous.lstrip())
            continue
        lines[k] = typeset_plain_math(line)
        if line.strip():
            previous = line


def _resolve(name: str) -> Any:
    module_name, _, attr = name.rpartition(".")
    try:
        return getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError):
        outer, _, cls = module_name.rpartition(".")
        return getattr(getattr(importlib.import_module(outer), cls), attr)


def first_paragraph(obj: Any) -> str:
    """The first paragraph of an object's docstring, on one line (``""`` if it has none).

    Parameters
    ----------
    obj : object
        A documented function, class or module.

    Returns
    -------
    str
    """
    doc = inspect.getdoc(obj) or ""
    return " ".join(doc.strip().split("\n\n", 1)[0].split())


class Glance(SphinxDirective):
    """``.. hierstl-glance::`` with one dotted name per content line."""

    has_content = True

    def run(self) -> list[nodes.Node]:
        rows = [".. list-table::", "   :header-rows: 1", "   :widths: 30 70", "",
                "   * - object", "     - what it is"]
        for name in (line.strip() for line in self.content):
            if not name:
                continue
            summary = typeset_plain_math(first_paragraph(_resolve(name)))
            rows += [f"   * - :py:obj:`{name}`", f"     - {summary}"]
        container = nodes.container(classes=["hierstl-glance"])
        self.state.nested_parse(StringList(rows, source="hierstl-glance"), self.content_offset,
                                container)
        return [container]


def setup(app: Any) -> dict[str, Any]:
    app.connect("autodoc-process-docstring", _process_docstring, priority=600)
    app.add_directive("hierstl-glance", Glance)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
