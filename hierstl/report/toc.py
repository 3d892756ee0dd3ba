"""The book's chapters as ``book/_toc.yml`` numbers them, for code that names a chapter.

The book is numbered (``options: numbered: true``) and ``_toc.yml`` alone sets the order, so a
chapter's number and page are facts of the table of contents, never of a file name or of text
typed in the code. :func:`chapter` gives a chapter's number, title and page from its slug, so the
command line and :func:`hierstl.report.findings` can name and link chapters without typing
``"section 5"`` or ``"03_relation.html"``.

The root page (``root:``) is not numbered; ``chapters:`` are numbered 1, 2, … and their
``sections:`` 1.1, 1.2, … in the order listed (Jupyter Book 1.x with ``numbered: true``). The
title is the first ``#`` heading of the page (a notebook's first markdown cell, a markdown
file's first line) with inline math ``$…$`` left as written.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from hierstl.errors import TocError

__all__ = ["BOOK_DIR", "Chapter", "chapter", "chapters"]

#: The book's source folder (``book/`` next to the package in a source checkout).
BOOK_DIR = Path(__file__).resolve().parents[2] / "book"


@dataclass(frozen=True)
class Chapter:
    """One page of the book as the table of contents numbers it.

    Parameters
    ----------
    slug : str
        The page's file name without extension (``"section5"``, ``"api/stl"``).
    number : str
        Its number as the book shows it (``"6"``, ``"14.2"``); ``""`` for the unnumbered root.
    title : str
        The page's first heading (inline math as written, ``$\\varphi$``).
    """

    slug: str
    number: str
    title: str

    @property
    def href(self) -> str:
        """The page's address relative to the book's root (``"section5.html"``)."""
        return f"{self.slug}.html"

    @property
    def label(self) -> str:
        """``"chapter 6"`` (``"section 14.2"`` for a section); the root page's title."""
        if not self.number:
            return self.title
        return ("chapter " if "." not in self.number else "section ") + self.number


def _toc_entries(text: str) -> list[tuple[int, str]]:
    """``(depth, slug)`` for every ``file:`` line of a ``_toc.yml`` (depth 0 = the root).

    The toc is a small, regular YAML file; it is read line by line so the library needs no YAML
    parser: ``root:`` is depth 0, each ``- file:`` is one deeper than the ``chapters:`` or
    ``sections:`` list that contains it, by indentation.
    """
    entries: list[tuple[int, str]] = []
    lists: list[int] = []  # indentation of the open chapters:/sections: keys
    for line in text.splitlines():
        stripped = line.split("#", 1)[0].rstrip()
        if not stripped.strip():
            continue
        indent = len(stripped) - len(stripped.lstrip())
        key = stripped.strip()
        if key.startswith("root:"):
            entries.append((0, key.split(":", 1)[1].strip()))
        elif key in ("chapters:", "sections:"):
            while lists and lists[-1] >= indent:
                lists.pop()
            lists.append(indent)
        elif key.startswith("- file:"):
            while lists and lists[-1] >= indent:
                lists.pop()
            entries.append((len(lists), key.split(":", 1)[1].strip()))
    return entries


def _page_title(book: Path, slug: str) -> str:
    for suffix in (".ipynb", ".md"):
        path = book / f"{slug}{suffix}"
        if not path.is_file():
            continue
        if suffix == ".ipynb":
            cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
            text = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
        else:
            text = path.read_text(encoding="utf-8")
        match = re.search(r"^# (.+)$", text, re.MULTILINE)
        if match:
            return match.group(1).strip()
        raise TocError(f"{path}: no '# ' heading to take the title from")
    raise TocError(f"_toc.yml lists {slug!r}, but {book}/{slug}.ipynb or .md does not exist")


@lru_cache(maxsize=8)
def _chapters(book: Path) -> tuple[Chapter, ...]:
    toc = book / "_toc.yml"
    if not toc.is_file():
        raise TocError(f"no table of contents at {toc}")
    counters: list[int] = []
    result = []
    for depth, slug in _toc_entries(toc.read_text(encoding="utf-8")):
        if depth == 0:
            number = ""
        else:
            del counters[depth:]
            while len(counters) < depth:
                counters.append(0)
            counters[depth - 1] += 1
            number = ".".join(str(c) for c in counters)
        result.append(Chapter(slug, number, _page_title(book, slug)))
    return tuple(result)


def chapters(book: Path | str | None = None) -> tuple[Chapter, ...]:
    """Every page of the book in the order of ``_toc.yml``, with its number and title.

    Parameters
    ----------
    book : path, optional
        The book's source folder; :data:`BOOK_DIR` by default.

    Returns
    -------
    tuple of Chapter
        The root page first (number ``""``), then chapters and their sections.

    Raises
    ------
    TocError
        If ``_toc.yml`` or a page it lists is missing, or a page has no ``#`` heading.
    """
    return _chapters(Path(book or BOOK_DIR).resolve())


def chapter(slug: str, book: Path | str | None = None) -> Chapter:
    """The page with this slug, numbered as the book numbers it.

    Parameters
    ----------
    slug : str
        The page's file name without extension, e.g. ``"section5"``.
    book : path, optional
        The book's source folder; :data:`BOOK_DIR` by default.

    Returns
    -------
    Chapter

    Raises
    ------
    TocError
        If no page of the table of contents has this slug (the message lists those that do).
    """
    pages = chapters(book)
    for page in pages:
        if page.slug == slug:
            return page
    raise TocError(f"chapter {slug!r} is not in _toc.yml; it lists "
                   + ", ".join(p.slug for p in pages))
