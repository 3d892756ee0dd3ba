"""One small HTML renderer for the rich display of reports in Jupyter (``_repr_html_``).

Reports, closed-loop summaries and certificates render as HTML tables whose cells wrap long
text (no raw text cut at the column edge of a notebook). Every value is escaped.
"""

from __future__ import annotations

import dataclasses
import html
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

__all__ = ["html_cell", "html_dataclass_table", "html_notes", "html_table", "html_title"]

_TABLE = ('<table style="border-collapse: collapse; margin: 0.3em 0; table-layout: auto; '
          'max-width: 100%;">')
_CELL = ('style="border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; '
         'vertical-align: top; white-space: pre-wrap; overflow-wrap: anywhere;"')


def html_cell(value: Any, float_format: str | None = ".6g") -> str:
    """One table cell's markup: an object with ``__html__()`` (e.g. a link) as it renders itself,
    a float with ``float_format`` (``None``: ``str``), anything else by ``str``; all escaped.

    Parameters
    ----------
    value : object
        The cell.
    float_format : str or None
        Format spec of floats.

    Returns
    -------
    str
    """
    render = getattr(value, "__html__", None)
    if callable(render):
        return str(render())
    if isinstance(value, float) and float_format is not None:
        return html.escape(format(value, float_format))
    return html.escape(str(value))


def html_table(headers: Sequence[str] | None, rows: Iterable[Sequence[Any]], *,
               caption: str = "", css_class: str | None = None,
               float_format: str | None = ".6g") -> str:
    """An HTML table with escaped cells — the one table renderer of the library.

    Two looks: without ``css_class`` the table styles itself (inline CSS, cells that wrap long
    text: reports shown in any notebook); with ``css_class`` it is a plain semantic table
    (``<caption>``, ``<thead>``, ``<tbody>``) that the page's stylesheet styles (the book's
    tables, :class:`hierstl.report.Table`).

    Parameters
    ----------
    headers : sequence of str or None
        Column titles (no header row if None).
    rows : iterable of sequences
        Cell values (see :func:`html_cell`).
    caption : str
        Shown above the table (semantic look only).
    css_class : str, optional
        The class of the semantic look.
    float_format : str or None
        Format spec of float cells (``None``: ``str``).

    Returns
    -------
    str
        The ``<table>`` element.
    """
    if css_class is not None:
        cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
        head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers or ())
        body = "".join("<tr>" + "".join(f"<td>{html_cell(c, float_format)}</td>" for c in r)
                       + "</tr>" for r in rows)
        thead = f"<thead><tr>{head}</tr></thead>" if headers else ""
        return f'<table class="{html.escape(css_class)}">{cap}{thead}<tbody>{body}</tbody></table>'
    out = [_TABLE]
    if headers:
        out.append("<tr>" + "".join(f"<th {_CELL}>{html.escape(str(h))}</th>" for h in headers)
                   + "</tr>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td {_CELL}>{html_cell(v, float_format)}</td>"
                                    for v in row) + "</tr>")
    out.append("</table>")
    return "".join(out)


def html_title(text: str, level: int = 4) -> str:
    """An escaped heading.

    Parameters
    ----------
    text : str
        The heading.
    level : int
        The heading level (``<h4>`` by default).

    Returns
    -------
    str
    """
    return f"<h{level}>{html.escape(text)}</h{level}>"


def html_notes(notes: Iterable[str]) -> str:
    """An escaped bullet list (empty string for no notes).

    Parameters
    ----------
    notes : iterable of str
        The items.

    Returns
    -------
    str
    """
    items = "".join(f"<li>{html.escape(n)}</li>" for n in notes)
    return f"<ul>{items}</ul>" if items else ""


def html_dataclass_table(obj: Any) -> str:
    """A two-column table of a dataclass's fields (arrays shown with 4 significant digits).

    Parameters
    ----------
    obj : dataclass instance
        E.g. a certificate.

    Returns
    -------
    str
        The ``<table>`` element.
    """
    rows = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray):
            value = np.array2string(value, precision=4)
        rows.append((f.name, value))
    return html_table(("field", "value"), rows)
