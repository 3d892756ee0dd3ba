"""Shared docstring entries: one home for the text of a parameter that several functions share.

Where several public functions take the same argument with the same meaning (the trace of
:func:`hierstl.stl.robustness` and :meth:`Formula.robustness`; the triple (Σ, Σ′, u_v) of the
relation checks), its numpydoc entry is written once and each docstring names it by a line
``{key}``. :func:`docstring_entries` fills those lines in when the function is defined, so
``help()``, Sphinx and :mod:`tests.test_docstrings` see the whole text (the idea of
matplotlib's ``_docstring.interpd``). Under ``python -OO`` there are no docstrings and nothing
is done. Bottom layer: imports nothing of hierstl.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TypeVar

__all__ = ["docstring_entries"]

_F = TypeVar("_F", bound=Callable)


def docstring_entries(entries: Mapping[str, str]) -> Callable[[_F], _F]:
    """A decorator that replaces each docstring line ``{key}`` by ``entries[key]``.

    Parameters
    ----------
    entries : mapping of str to str
        The shared entries (numpydoc text, unindented; lines after the first keep their own
        relative indentation).

    Returns
    -------
    callable
        ``decorate(fn)``: ``fn`` itself, each line of its docstring that is exactly ``{key}``
        (spaces around it allowed) replaced by the entry, indented like that line.

    Raises
    ------
    KeyError
        If a line names ``{key}`` with braces around an identifier that ``entries`` lacks (a
        typo in a docstring, caught when the module is imported).
    """

    def decorate(fn: _F) -> _F:
        if not fn.__doc__:  # python -OO strips docstrings
            return fn
        lines = []
        for line in fn.__doc__.split("\n"):
            key = line.strip()
            if key[:1] == "{" and key[-1:] == "}" and key[1:-1].isidentifier():
                indent = line[: len(line) - len(line.lstrip())]
                lines += [indent + entry for entry in entries[key[1:-1]].split("\n")]
            else:
                lines.append(line)
        fn.__doc__ = "\n".join(lines)
        return fn

    return decorate
