"""The built book's prose cannot drift from the book: a static scan of every page.

(a) every "chapter N", "section N.M", "Fig. N.M" and "Table N.M" in the visible text is a link
    to the page, figure or table that has that number (so no number is typed by hand);
(b) no TeX-like fragment (``^{``, ``_{``, ``\\varphi``, ``S^Σ``, ``_φ``) is visible outside
    typeset math — page titles (``<title>``) and the navigation included;
(c) no heading is numbered twice ("8.1. 1. …": a numbered book with a hand-numbered heading);
(d) no table cell shows a bare ``nan``.

Visible text is everything a reader sees as prose: the body, the navigation, the page's
``<title>``, captions and table cells (also those a notebook prints as HTML). Excluded are
scripts, styles, typeset math (Sphinx's ``math`` elements, which MathJax renders) and program
text shown in monospace (notebook input cells, literal blocks, printed text outputs, inline
literals such as ``"^ε"``).
"""

from __future__ import annotations

import posixpath
import re
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

import pytest
from bookserve import book_pages

#: the tests of the built book (the scan's own tests below run without one)
needs_book = pytest.mark.browser

#: typed references that the book numbers itself (the paper's "Fig. 2", "Section V" are not)
REFERENCE = re.compile(r"\b(?:(?P<kind>[Cc]hapters?|[Ss]ections?)\s+(?P<number>\d+(?:\.\d+)*)|"
                       r"(?P<fkind>Figs?\.|Tables?)\s+(?P<fnumber>\d+\.\d+))")
#: TeX source a reader should never see: braces after ^/_, control words, ^ or _ glued to a
#: Greek letter (plain-text math such as "S^Σ′_φ^ε", "ρ^φ"; an identifier like phi^eps in a
#: program's message is not flagged)
GREEK = "\u0370-\u03FF"
TEX = re.compile(rf"\^\{{|_\{{|\\(?:[a-zA-Z]{{2,}})\b|[{GREEK}]\^|\^[{GREEK}]|_[{GREEK}]")
#: a heading's own number followed by a second, typed one: "8.1. 1. Title", "3. 2) Title"
DOUBLE_NUMBER = re.compile(r"^\s*\d+(?:\.\d+)*\.\s+\(?\d+(?:\.\d+)*[.):]\s")
NAN = re.compile(r"^\s*[-+]?nan\s*$", re.IGNORECASE)
BLOCK = {"p", "div", "li", "td", "th", "h1", "h2", "h3", "h4", "h5", "h6", "figcaption", "dt",
         "dd", "section", "nav", "table", "tr", "pre"}
SKIPPED_TAGS = {"script", "style", "noscript", "svg", "template"}
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
        "track", "wbr"}


def _skipped(tag: str, classes: set[str]) -> bool:
    return (tag in SKIPPED_TAGS or tag in {"mjx-container", "pre", "code"} or "math" in classes
            or "cell_input" in classes or "highlight" in classes)


@dataclass
class Page:
    """What the scan sees of one page."""

    rel: str
    title: str = ""
    #: (text, href of the enclosing <a> or None), for every visible text run
    texts: list[tuple[str, str | None]] = field(default_factory=list)
    headings: list[str] = field(default_factory=list)
    cells: list[str] = field(default_factory=list)
    number: str = ""  # the page's own number (its h1's section number)
    #: id of a figure/table → its caption number ("Fig. 6.1", "Table 2.1")
    captions: dict[str, str] = field(default_factory=dict)


class _Scanner(HTMLParser):
    def __init__(self, page: Page) -> None:
        super().__init__(convert_charrefs=True)
        self.page = page
        self.stack: list[tuple[str, bool, str | None]] = []  # tag, skipped, link
        self.heading: list[str] | None = None
        self.cell: list[str] | None = None
        self.h1_number: list[str] | None = None
        self.numbered: list[str] = []  # ids of open figure/table elements
        self.caption: list[str] | None = None
        self.in_title = False

    def _skipping(self) -> bool:
        return any(skip for _, skip, _ in self.stack)

    def _link(self) -> str | None:
        for _, _, link in reversed(self.stack):
            if link is not None:
                return link
        return None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        classes = set(a.get("class", "").split())
        if tag == "title":
            self.in_title = True
        if tag in VOID:
            return
        link = a.get("href") if tag == "a" else None
        self.stack.append((tag, _skipped(tag, classes), link))
        if tag in {"h1", "h2", "h3", "h4", "h5", "h6"} and not self._skipping():
            self.heading = []
        if tag in {"td", "th"}:
            self.cell = []
        if tag in {"figure", "table", "div"} and a.get("id") and (
                tag != "div" or "figure" in classes or "math" in classes):
            self.numbered.append(a["id"])
        if tag == "span" and "caption-number" in classes:
            self.caption = []
        if tag == "span" and "section-number" in classes and self.heading is not None \
                and self.stack[-2][0] == "h1" and not self.page.number:
            self.h1_number = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "title":
            self.in_title = False
        if tag in VOID:
            return
        while self.stack:
            open_tag, _, _ = self.stack.pop()
            self._close(open_tag)
            if open_tag == tag:
                break

    def _close(self, tag: str) -> None:
        if tag in BLOCK:
            self.page.texts.append(("\n", None))  # text of two blocks is never one sentence
        if tag in {"h1", "h2", "h3", "h4", "h5", "h6"} and self.heading is not None:
            self.page.headings.append(" ".join("".join(self.heading).split()))
            self.heading = None
        elif tag in {"td", "th"} and self.cell is not None:
            self.page.cells.append("".join(self.cell))
            self.cell = None
        elif tag == "span" and self.caption is not None:
            text = " ".join("".join(self.caption).split())
            if self.numbered:
                self.page.captions.setdefault(self.numbered[-1], text)
            self.caption = None
        elif tag == "span" and self.h1_number is not None:
            self.page.number = "".join(self.h1_number).strip().rstrip(".")
            self.h1_number = None
        elif tag in {"figure", "table"} and self.numbered:
            self.numbered.pop()

    def handle_data(self, data: str) -> None:
        if self.in_title:
            self.page.title += data
            return
        if self._skipping():
            return
        for part in (self.heading, self.cell, self.caption, self.h1_number):
            if part is not None:
                part.append(data)
        if self.caption is None and self.h1_number is None:  # a caption: not a reference
            self.page.texts.append((data, self._link()))


def scan(path: Path, root: Path) -> Page:
    page = Page(path.relative_to(root).as_posix())
    scanner = _Scanner(page)
    scanner.feed(path.read_text(encoding="utf-8"))
    scanner.close()
    return page


@pytest.fixture(scope="module")
def pages(built_html: Path) -> dict[str, Page]:
    return {p.relative_to(built_html).as_posix(): scan(p, built_html)
            for p in book_pages(built_html)}


def _joined(page: Page) -> list[tuple[str, str | None]]:
    """Adjacent text runs with the same link joined (a link's text may be split by tags)."""
    runs: list[tuple[str, str | None]] = []
    for text, link in page.texts:
        if runs and runs[-1][1] == link:
            runs[-1] = (runs[-1][0] + text, link)
        else:
            runs.append((text, link))
    return runs


def _target(page: Page, href: str) -> tuple[str, str]:
    path, _, fragment = href.partition("#")
    if not path:
        return page.rel, fragment
    return posixpath.normpath(posixpath.join(posixpath.dirname(page.rel), path)), fragment


def reference_problems(pages: dict[str, Page]) -> list[str]:
    problems = []
    for page in pages.values():
        runs = _joined(page)
        for text, link in runs:
            for m in REFERENCE.finditer(text):
                kind = (m.group("kind") or m.group("fkind")).lower()
                number = m.group("number") or m.group("fnumber")
                context = " ".join(text[max(0, m.start() - 40):m.end() + 20].split())
                if link is None:
                    problems.append(f"{page.rel}: typed, not a link: “…{context}…”")
                    continue
                target, fragment = _target(page, link)
                dest = pages.get(target)
                if dest is None:
                    problems.append(f"{page.rel}: “{m.group(0)}” links to missing {link}")
                elif kind.startswith(("chapter", "section")) and not fragment:
                    if dest.number != number:
                        problems.append(f"{page.rel}: “{m.group(0)}” links to {target}, which "
                                        f"is numbered {dest.number or '(unnumbered)'}")
                elif kind.startswith(("fig", "table")):
                    shown = dest.captions.get(fragment, "")
                    want = ("Fig. " if kind.startswith("fig") else "Table ") + number
                    if shown != want:
                        problems.append(f"{page.rel}: “{m.group(0)}” links to {link}, which is "
                                        f"“{shown or 'not a numbered figure/table'}”")
    return problems


def tex_problems(pages: dict[str, Page]) -> list[str]:
    problems = []
    for page in pages.values():
        for where, text in [("<title>", page.title)] + [("text", t) for t, _ in _joined(page)]:
            for m in TEX.finditer(text):
                context = " ".join(text[max(0, m.start() - 30):m.end() + 30].split())
                problems.append(f"{page.rel} {where}: raw TeX “{m.group(0)}” in “…{context}…”")
    return problems


def heading_problems(pages: dict[str, Page]) -> list[str]:
    return [f"{page.rel}: heading numbered twice: “{h}”" for page in pages.values()
            for h in page.headings if DOUBLE_NUMBER.match(h)]


def nan_problems(pages: dict[str, Page]) -> list[str]:
    return [f"{page.rel}: table cell shows “{c.strip()}”" for page in pages.values()
            for c in page.cells if NAN.match(c)]


def _report(problems: list[str]) -> str:
    shown = "\n".join(problems[:60])
    more = f"\n… and {len(problems) - 60} more" if len(problems) > 60 else ""
    return f"{len(problems)} problem(s):\n{shown}{more}"


@needs_book
def test_the_scan_sees_the_book(pages):
    """The scan is not vacuous: chapters are numbered and numbered figures are found."""
    numbered = [p for p in pages.values() if p.number]
    assert len(numbered) >= 10, sorted(pages)
    assert sum(len(p.captions) for p in pages.values()) >= 10
    assert all(p.title for p in pages.values())


@needs_book
def test_the_library_numbers_chapters_as_the_book_does(pages):
    """hierstl.report.chapter (read from _toc.yml) agrees with the numbers the build printed."""
    from hierstl.report import chapters

    for page in chapters():
        assert pages[page.href].number == page.number, page


@needs_book
@pytest.mark.parametrize("check", [reference_problems, tex_problems, heading_problems,
                                   nan_problems],
                         ids=["(a) typed references are links to that number",
                              "(b) no TeX outside typeset math",
                              "(c) no heading numbered twice", "(d) no nan table cell"])
def test_the_built_book(pages, check):
    problems = check(pages)
    assert not problems, _report(problems)


# -- the scan itself, on hand-made pages (run without a built book) ---------------------------

_CHAPTER = ('<html><head><title>Relations — hierstl</title></head><body>'
            '<h1><span class="section-number">4. </span>Relations</h1>'
            '<figure id="fig-a"><img src="x.png"/><figcaption><p><span class="caption-number">'
            'Fig. 4.1 </span><span class="caption-text">A.</span></p></figcaption></figure>'
            '<p>{body}</p><table><tr><td>{cell}</td></tr></table></body></html>')


def _pages(tmp_path: Path, body: str, cell: str = "1.0") -> dict[str, Page]:
    (tmp_path / "relation.html").write_text(_CHAPTER.format(body=body, cell=cell))
    (tmp_path / "other.html").write_text(
        _CHAPTER.replace("4. ", "5. ").replace("Fig. 4.1", "Fig. 5.1").format(body="", cell=""))
    return {p.name: scan(p, tmp_path) for p in sorted(tmp_path.glob("*.html"))}


@pytest.mark.parametrize("body, bad", [
    ('see chapter 5', True),
    ('see <a href="other.html">chapter 5</a>', False),
    ('see <a href="other.html">chapter 4</a>', True),
    ('see <a href="relation.html#fig-a"><span>Fig. 4.1</span></a>', False),
    ('see <a href="other.html#fig-a">Fig. 4.1</a>', True),
    ('see Fig. 4.1', True),
    ('the paper\'s Fig. 2 and Section V', False),
    ('chapter <a href="other.html">5</a>', False),
])
def test_scan_finds_typed_references(tmp_path, body, bad):
    assert bool(reference_problems(_pages(tmp_path, body))) is bad


@pytest.mark.parametrize("body, bad", [
    (r"ρ^{φ^ε}(q)", True), (r"T_{φ^ε}", True), (r"\(\varphi\)", True), ("S^Σ′_φ^ε", True),
    (r'<span class="math notranslate">\(\varphi^{\varepsilon}\)</span>', False),
    ('<div class="cell_input"><pre>x_{k} = r"\\varphi"</pre></div>', False),
    ('a name + <code class="docutils literal">"^ε"</code>', False),
    ("x₁ ≤ 5, fig1_workspace, 2 ^ 3", False),
])
def test_scan_finds_raw_tex(tmp_path, body, bad):
    assert bool(tex_problems(_pages(tmp_path, body))) is bad


def test_scan_finds_tex_in_the_title(tmp_path):
    (tmp_path / "a.html").write_text(r"<html><head><title>STL and \(\varphi^\varepsilon\)"
                                     r"</title></head><body></body></html>")
    assert tex_problems({"a.html": scan(tmp_path / "a.html", tmp_path)})


@pytest.mark.parametrize("heading, bad", [
    ('<span class="section-number">8.1. </span>1. Tasks in any order', True),
    ('<span class="section-number">8.1. </span>Tasks in any order', False),
    ('<span class="section-number">8.1. </span>2D results', False),
])
def test_scan_finds_double_numbers(tmp_path, heading, bad):
    body = f"</p><h2>{heading}</h2><p>"
    assert bool(heading_problems(_pages(tmp_path, body))) is bad


@pytest.mark.parametrize("cell, bad", [("nan", True), (" NaN ", True), ("nanometre", False),
                                       ("1.5", False)])
def test_scan_finds_nan_cells(tmp_path, cell, bad):
    assert bool(nan_problems(_pages(tmp_path, "", cell=cell))) is bad
