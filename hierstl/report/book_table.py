"""Tables that render as HTML in the notebook and as text elsewhere (`Table`, `Link`)."""

from __future__ import annotations

import html
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from hierstl._html import html_table

__all__ = ["Link", "Table"]

# --------------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Link:
    """A table cell that links to a page of the book (``href`` relative to the page).

    Parameters
    ----------
    text : str
        The cell's text (also its plain-text form).
    href : str
        The link target, relative to the page the table is shown on.
    """

    text: str
    href: str

    def __str__(self) -> str:
        return self.text

    def __html__(self) -> str:
        """The cell's markup (escaped): ``<a href="…">text</a>``."""
        return f'<a href="{html.escape(self.href)}">{html.escape(self.text)}</a>'


@dataclass(frozen=True, init=False)
class Table:
    """An immutable table: column names and rows of cells (strings, numbers or :class:`Link`).

    Parameters
    ----------
    columns
        Column names.
    rows
        One sequence of cells per row, each of ``len(columns)``.
    title
        Shown above the table (HTML caption; first line of the text form).

    Raises
    ------
    ValueError
        If a row does not have one cell per column.
    """

    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    title: str

    def __init__(self, columns: Iterable[Any], rows: Iterable[Iterable[Any]],
                 title: str = "") -> None:
        object.__setattr__(self, "columns", tuple(str(c) for c in columns))
        object.__setattr__(self, "rows", tuple(tuple(r) for r in rows))
        object.__setattr__(self, "title", title)
        if not self.columns:
            raise ValueError("columns: a table needs at least one column")
        for i, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise ValueError(f"rows[{i}]: has {len(row)} cells, expected {len(self.columns)}"
                                 f" (columns {list(self.columns)})")

    def column(self, name: str) -> tuple[Any, ...]:
        """The cells of one column.

        Parameters
        ----------
        name : str
            The column name.

        Returns
        -------
        tuple
            The column's cells, one per row.

        Raises
        ------
        KeyError
            If there is no column ``name``.
        """
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns are {list(self.columns)}")
        i = self.columns.index(name)
        return tuple(r[i] for r in self.rows)

    def __str__(self) -> str:
        cells = [list(self.columns)] + [[str(c) for c in r] for r in self.rows]
        widths = [max(len(line) for row in cells for line in row[j].split("\n"))
                  for j in range(len(self.columns))]
        lines = [self.title] if self.title else []
        for n, row in enumerate(cells):
            lines.append(" | ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
            if n == 0:
                lines.append("-+-".join("-" * w for w in widths))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return str(self)

    def _repr_html_(self) -> str:
        return html_table(self.columns, self.rows, caption=self.title, css_class="hierstl-table",
                          float_format=None)
