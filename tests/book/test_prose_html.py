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


# -- written for readers: the blocks a reader sees, and what may not be in them -----------------
#
# A second scan keeps every visible block of a page with the kind of thing it is: ``input`` (a
# notebook's code cell as shown), ``output`` (what a cell printed), ``caption`` (a figure's or
# table's caption), ``cell`` (a table cell) or ``prose`` (everything else: paragraphs, list
# items, headings, admonitions, the navigation). Unlike the scan above it keeps monospace text
# (a code cell, an inline literal is as visible as a paragraph).

#: the longest code cell a page may show (longer ones belong in the library)
MAX_CELL_LINES = 25
#: words of how the book is made, not of what it says (outside the reproducibility chapter)
INTERNAL = [
    (re.compile(r"\bthe issue'?s?\b|\bissue \d+\b", re.IGNORECASE), "an issue of the tracker"),
    (re.compile(r"Targets missed", re.IGNORECASE), "a to-do list"),
    (re.compile(r"\bnbval\b"), "the stored-output check"),
    (re.compile(r"module added\s+later", re.IGNORECASE), "a note to contributors"),
    (re.compile(r"\bplaceholder —", re.IGNORECASE), "a placeholder"),
    (re.compile(r"\bfor this edition\b", re.IGNORECASE), "a note about this edition"),
]
INTERNAL_ALLOWED = {"reproducibility.html"}
#: capability statements that the construction itself contradicts (its refusals are shown by
#: running it, report.construction_support)
STALE = [
    re.compile(r"refuses?\s+`?Release`?\s+explicitly", re.IGNORECASE),
    re.compile(r"refuses?\s+formulas\s+outside\s+its\s+fragment", re.IGNORECASE),
    re.compile(r"\(same order\)"),
]
#: generated phrasing that does not read as English
SLIPS = [
    (re.compile(r"\w\(s\)"), "a plural written “(s)”"),
    (re.compile(r"\b1 (?:runs|steps|cells|realizations|seconds)\b"), "“1” with a plural"),
    (re.compile(r"\b(\d+ [a-z]+) with \1\b"), "a phrase repeated (“100 runs with 100 runs”)"),
    (re.compile(r"between 0\.0+ and 1\.0+ over"), "a range that says nothing"),
    (re.compile(r"(?<![\w.])-0\.0+(?![\d]*[1-9])(?!\d)"), "a negative zero"),
    (re.compile(r"\bn\.d\."), "a citation without its year"),
    (re.compile(r"\[\d+\]\s*\[[A-Z][a-z]+(?: et al\.| and [A-Z])"), "a doubled citation"),
    (re.compile(r"\b0 / —"), "a count of an unsupported cell"),
]
#: a caption that repeats its own kind of label ("Fig. 6.2 Paper Fig. 1: …")
CAPTION_LABEL = re.compile(r"^Fig\.\s*\d+(?:\.\d+)*\s+(?:Paper\s+)?Fig(?:ure|\.)\s*\d+\s*:")
#: a commit hash (the provenance of a stored run)
COMMIT = re.compile(r"\bcommits?\s+`?[0-9a-f]{7,40}\b")
#: a file of stored results that a page reads
STORED = re.compile(r"benchmarks/results(?:/[\w.]+|\.json)")


@dataclass
class Blocks:
    """A page's visible blocks, each as (kind, text), and its code cells as shown."""

    rel: str
    blocks: list[tuple[str, str]] = field(default_factory=list)
    inputs: list[str] = field(default_factory=list)
    headings: list[str] = field(default_factory=list)
    links: set[str] = field(default_factory=set)  # targets of the body's links, as page paths


class _BlockScanner(HTMLParser):
    def __init__(self, page: Blocks) -> None:
        super().__init__(convert_charrefs=True)
        self.page = page
        self.stack: list[tuple[str, set[str]]] = []
        self.buffers: list[list[str]] = [[]]
        self.heading: list[str] | None = None
        self.skip = 0
        self.nav = 0
        self.code: list[str] | None = None  # the text of the open code cell's input

    def _kind(self) -> str:
        tags = {t for t, _ in self.stack}
        if "figcaption" in tags or "caption" in tags:  # a notebook's figure sits in its output
            return "caption"
        for _, classes in reversed(self.stack):
            if "cell_input" in classes:
                return "input"
            if "cell_output" in classes or "output" in classes:
                return "output"
        if tags & {"td", "th"}:
            return "cell"
        return "prose"

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "a" and not self.nav and a.get("href"):
            self.page.links.add(a["href"])
        if tag in VOID:
            return
        classes = set(a.get("class", "").split())
        self.stack.append((tag, classes))
        if tag in SKIPPED_TAGS or tag == "head":
            self.skip += 1
        if tag == "nav" or "bd-sidebar-primary" in classes or "bd-header" in classes:
            self.nav += 1
        if "cell_input" in classes and self.code is None:
            self.code = []
        if tag in BLOCK or tag == "figcaption":
            self.buffers.append([])
        if tag in {"h1", "h2", "h3", "h4", "h5", "h6"}:
            self.heading = []

    def handle_endtag(self, tag: str) -> None:
        if tag in VOID:
            return
        while self.stack:
            open_tag, classes = self.stack[-1]
            kind = self._kind()
            self.stack.pop()
            if open_tag in SKIPPED_TAGS or open_tag == "head":
                self.skip -= 1
            if open_tag == "nav" or "bd-sidebar-primary" in classes or "bd-header" in classes:
                self.nav -= 1
            if "cell_input" in classes and self.code is not None:
                self.page.inputs.append("".join(self.code).strip("\n"))
                self.code = None
            if open_tag in BLOCK or open_tag == "figcaption":
                text = "".join(self.buffers.pop())
                if text.strip():
                    self.page.blocks.append((kind, text))
            if open_tag in {"h1", "h2", "h3", "h4", "h5", "h6"} and self.heading is not None:
                self.page.headings.append(" ".join("".join(self.heading).split()))
                self.heading = None
            if open_tag == tag:
                break

    def handle_data(self, data: str) -> None:
        if self.skip:
            return
        if self.code is not None:
            self.code.append(data)
            return
        self.buffers[-1].append(data)
        if self.heading is not None:
            self.heading.append(data)


def scan_blocks(path: Path, root: Path) -> Blocks:
    page = Blocks(path.relative_to(root).as_posix())
    scanner = _BlockScanner(page)
    scanner.feed(path.read_text(encoding="utf-8"))
    scanner.close()
    return page


@pytest.fixture(scope="module")
def blocks(built_html: Path) -> dict[str, Blocks]:
    return {p.relative_to(built_html).as_posix(): scan_blocks(p, built_html)
            for p in book_pages(built_html) if not p.relative_to(built_html).parts[0] == "api"
            and p.name not in {"genindex.html", "search.html", "py-modindex.html"}}


def _context(text: str, m: re.Match[str]) -> str:
    return " ".join(text[max(0, m.start() - 40):m.end() + 30].split())


def internal_word_problems(pages: dict[str, Blocks]) -> list[str]:
    return [f"{p.rel}: {why} ({kind}): “…{_context(text, m)}…”"
            for p in pages.values() if p.rel not in INTERNAL_ALLOWED
            for kind, text in p.blocks + [("input", i) for i in p.inputs]
            for rx, why in INTERNAL for m in rx.finditer(text)]


def stale_capability_problems(pages: dict[str, Blocks]) -> list[str]:
    return [f"{p.rel}: stale statement “…{_context(text, m)}…”"
            for p in pages.values() for _, text in p.blocks for rx in STALE
            for m in rx.finditer(text)]


def glue_cell_problems(pages: dict[str, Blocks]) -> list[str]:
    return [f"{p.rel}: a visible cell computes a glued value: “{i.splitlines()[0][:70]}…”"
            for p in pages.values() for i in p.inputs if re.search(r"\bglue\(", i)]


def long_cell_problems(pages: dict[str, Blocks]) -> list[str]:
    return [f"{p.rel}: a visible cell of {len(i.splitlines())} lines (at most {MAX_CELL_LINES}): "
            f"“{i.splitlines()[0][:60]}…”"
            for p in pages.values() for i in p.inputs if len(i.splitlines()) > MAX_CELL_LINES]


def slip_problems(pages: dict[str, Blocks]) -> list[str]:
    problems = [f"{p.rel}: {why} ({kind}): “…{_context(text, m)}…”"
                for p in pages.values() for kind, text in p.blocks if kind != "input"
                for rx, why in SLIPS for m in rx.finditer(text)]
    problems += [f"{p.rel}: caption “{' '.join(text.split())[:70]}”"
                 for p in pages.values() for kind, text in p.blocks
                 if kind == "caption" and CAPTION_LABEL.match(" ".join(text.split()))]
    return problems


def cut_message_problems(pages: dict[str, Blocks]) -> list[str]:
    """A message shortened to a number of characters stops wherever that number falls, often
    inside a word: a shown code cell that slices a message or a guarantee (``message[:400]``,
    ``str(x)[:80]``), and a printed paragraph or table cell that ends in a word glued to "…"
    or "...", are flagged. (Wrapping is fine: ``textwrap`` breaks between words.)"""
    sliced = re.compile(r"(?:(?:message|guarantee|note|status)['\"]?\]?|str\([^)]*\))"
                        r"\s*\[\s*:\s*\d+\s*\]")
    glued = re.compile(r"[A-Za-z]{2,}(?:…|\.\.\.)\s*$")
    problems = [f"{p.rel}: a shown cell cuts a message to a length: “…{_context(i, m)}…”"
                for p in pages.values() for i in p.inputs for m in sliced.finditer(i)]
    for p in pages.values():
        for kind, text in p.blocks:
            if kind not in {"cell", "output"}:
                continue
            for paragraph in re.split(r"\n\s*\n", text):
                if glued.search(paragraph.rstrip()):
                    problems.append(f"{p.rel}: a message cut short ({kind}): "
                                    f"“…{paragraph.rstrip()[-60:]}”")
    return problems


def stored_run_problems(pages: dict[str, Blocks]) -> list[str]:
    """Every block that names a file of stored results also gives its provenance (a commit)."""
    return [f"{p.rel}: reads {m.group(0)} without saying when it was computed (commit, date): "
            f"“…{_context(text, m)}…”"
            for p in pages.values() for kind, text in p.blocks if kind != "input"
            for m in STORED.finditer(text) if not COMMIT.search(text)]


@needs_book
@pytest.mark.parametrize("check", [internal_word_problems, stale_capability_problems,
                                   glue_cell_problems, long_cell_problems, slip_problems,
                                   cut_message_problems, stored_run_problems],
                         ids=["(e) no word of how the book is made",
                              "(f) no stale capability statement",
                              "(g) no visible glue( cell",
                              f"(h) no visible code cell over {MAX_CELL_LINES} lines",
                              "(i) generated phrasing reads as English",
                              "(j) no message cut mid-word",
                              "(k) a stored run says where it comes from"])
def test_written_for_readers(blocks, check):
    problems = check(blocks)
    assert not problems, _report(problems)


@needs_book
def test_the_block_scan_sees_the_book(blocks):
    """The second scan is not vacuous: it sees code cells, outputs, captions and table cells."""
    kinds = {kind for p in blocks.values() for kind, _ in p.blocks}
    assert {"prose", "output", "caption", "cell"} <= kinds
    assert sum(len(p.inputs) for p in blocks.values()) >= 50


@needs_book
def test_start_here(blocks):
    """The overview tells a new reader how to install, what the library cannot do, and where
    every chapter is: an install section with ``pip install -e``, one Limitations section (on
    the overview, nowhere else), a glossary, and a link to every chapter of the book."""
    from hierstl.report import chapters

    overview = blocks["overview.html"]
    headings = [h.lower() for h in overview.headings]
    assert any("install" in h for h in headings), overview.headings
    text = "\n".join(t for _, t in overview.blocks) + "\n".join(overview.inputs)
    assert "pip install -e" in text and "make figures" in text
    assert any(h.rstrip("#").strip().endswith("limitations") for h in headings)
    elsewhere = [p.rel for p in blocks.values() if p.rel != "overview.html"
                 and any(h.lower().rstrip("#").strip().endswith("limitations")
                         for h in p.headings)]
    assert not elsewhere, f"a second Limitations section: {elsewhere}"
    assert any("glossary" in h for h in headings)
    linked = {posixpath.normpath(href.partition("#")[0]) for href in overview.links}
    missing = [c.href for c in chapters() if c.href != "overview.html"
               and not c.href.startswith("api/") and c.href not in linked]
    assert not missing, f"the overview does not link to {missing}"


@needs_book
def test_the_stlpy_verdict_has_one_source(blocks):
    """The first page's stlpy sentence and the stlpy chapter's are the same text (one function
    writes both), and it names the horizons, the timeouts and the run's limits."""
    def verdict(page: Blocks) -> str:
        found = [" ".join(t.split()) for _, t in page.blocks if "stlpy comparison" in t
                 or "scenario × horizon" in t]
        return next((t for t in found if "cells" in t), "")

    first = verdict(blocks["intro.html"])
    chapter = "\n".join(" ".join(t.split()) for _, t in blocks["stlpy_benchmarks.html"].blocks)
    assert first, "the first page has no stlpy verdict"
    core = first.split(":", 1)[1].strip() if first.startswith("stlpy comparison") else first
    assert core[:200] in chapter, core[:200]
    for needed in ("timeout", "horizon", "cap"):
        assert needed in first.lower(), f"the verdict does not mention {needed}: {first}"


# -- the second scan, on hand-made pages ------------------------------------------------------

_NOTEBOOK = ('<html><head><title>T — hierstl</title></head><body><nav><a href="x.html">x</a>'
             '</nav><main><h1>Overview</h1><p>{body}</p>'
             '<div class="cell docutils container"><div class="cell_input docutils container">'
             '<div class="highlight"><pre>{code}</pre></div></div>'
             '<div class="cell_output docutils container"><div class="output stream">'
             '<pre>{out}</pre></div></div></div>'
             '<figure><figcaption><p><span class="caption-number">Fig. 6.2 </span>'
             '<span class="caption-text">{caption}</span></p></figcaption></figure>'
             '<table><tr><td>{cell}</td></tr></table></main></body></html>')


def _blocks(tmp_path: Path, body: str = "", code: str = "x = 1", out: str = "",
            caption: str = "A figure.", cell: str = "1.0") -> dict[str, Blocks]:
    (tmp_path / "page.html").write_text(_NOTEBOOK.format(body=body, code=code, out=out,
                                                         caption=caption, cell=cell))
    return {"page.html": scan_blocks(tmp_path / "page.html", tmp_path)}


@pytest.mark.parametrize("kw, check, bad", [
    ({"body": "The issue's targets, measured"}, internal_word_problems, True),
    ({"out": "Targets missed: none"}, internal_word_problems, True),
    ({"code": "# not checked by nbval"}, internal_word_problems, True),
    ({"body": "the tissue of the matter"}, internal_word_problems, False),
    ({"body": "layers like the tTLT refuse Release explicitly"}, stale_capability_problems,
     True),
    ({"body": "the construction refuses formulas outside its fragment"},
     stale_capability_problems, True),
    ({"code": "glue('a', 1, display=False)"}, glue_cell_problems, True),
    ({"code": "glued = 1"}, glue_cell_problems, False),
    ({"code": "\n".join(["x = 1"] * 26)}, long_cell_problems, True),
    ({"code": "\n".join(["x = 1"] * 25)}, long_cell_problems, False),
    ({"out": "took 2 step(s)"}, slip_problems, True),
    ({"cell": "0.50 (1 runs‡)"}, slip_problems, True),
    ({"cell": "0.50 (1 run‡)"}, slip_problems, False),
    ({"body": "100 realizations with 100 realizations"}, slip_problems, True),
    ({"body": "its success rate lies between 0.00 and 1.00 over the 10 cells"}, slip_problems,
     True),
    ({"out": "rho = -0.0000 and -0.000"}, slip_problems, True),
    ({"out": "rho = -0.0060, 10.000"}, slip_problems, False),
    ({"body": "Yu and Dimarogonas, n.d."}, slip_problems, True),
    ({"body": "[27] [Yu et al., 2021]"}, slip_problems, True),
    ({"body": "[27] (Yu et al., 2021)"}, slip_problems, False),
    ({"cell": "0 / —"}, slip_problems, True),
    ({"caption": "Paper Fig. 1: the workspace"}, slip_problems, True),
    ({"caption": "The workspace (the paper's Fig. 1)."}, slip_problems, False),
    ({"code": "print(f\"{r['scenario']}: {r['message'][:400]}\")"}, cut_message_problems, True),
    ({"code": "print(name, tree.guarantee[:110])"}, cut_message_problems, True),
    ({"code": "print(rows[:3], x[:, 1:])"}, cut_message_problems, False),
    ({"out": "door_puzzle (T = 25): InfeasibleSpecificationError: the tube of F[0,25] K1 excl…"},
     cut_message_problems, True),
    ({"cell": "the construction says: the tube of F[0,25] K1 excludes z0 at st..."},
     cut_message_problems, True),
    ({"out": "door_puzzle (T = 25): InfeasibleSpecificationError: the tube of\nF[0,25] K1 "
             "excludes z0 at step 0\n\nreach_avoid (T = 10): the root is\nempty"},
     cut_message_problems, False),
    ({"body": "read from benchmarks/results/stlpy_table.json"}, stored_run_problems, True),
    ({"body": "read from benchmarks/results/stlpy_table.json (commit cc048df, 2026-12-18)"},
     stored_run_problems, False),
])
def test_block_scan_finds(tmp_path, kw, check, bad):
    assert bool(check(_blocks(tmp_path, **kw))) is bad
