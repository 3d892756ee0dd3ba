"""The built book loads nothing from another host: a static scan of every .html, .css and .js.

What counts as a *load* (and fails the test when it points at ``http(s)://`` or ``//``):

* HTML: ``src``/``href``/``srcset``/``data``/``poster`` of ``script``, ``link``, ``img``,
  ``iframe``, ``source``, ``video``, ``audio``, ``embed``, ``object``, ``input``; ``url(…)`` in
  inline styles; any absolute URL string inside an inline ``<script>`` (they are short
  configuration snippets — e.g. sphinx-thebe's ``THEBE_JS_URL``, which is why that extension is
  not loaded);
* CSS: ``url(…)`` and ``@import``;
* JS: ``import(…)``, ``importScripts(…)``, ``fetch(…)``, ``new Worker(…)``, assignments to
  ``.src``/``.href`` and ``setAttribute("src"|"href", …)`` with an absolute URL literal, and any
  URL on a known CDN, font or analytics host.

Plain links (``<a href>``), licence comments and XML namespace strings are not loads. The
authoritative check is the browser test, which records every request a page makes; this scan
catches what a page *could* load on interaction (menus, buttons) and runs without a browser.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser  # needs the built book: runs after `make book`

ABSOLUTE = re.compile(r"^\s*(?:https?:)?//", re.IGNORECASE)
LOAD_ATTRS = {"src", "href", "srcset", "data", "poster"}
LOAD_TAGS = {"script", "link", "img", "iframe", "source", "video", "audio", "embed", "object",
             "input", "track"}
URL_LITERAL = re.compile(r"""["'`]((?:https?:)?//[^"'`\s]+)""", re.IGNORECASE)
CSS_LOAD = re.compile(r"""(?:url\(\s*["']?|@import\s+["'])\s*((?:https?:)?//[^"')\s]+)""",
                      re.IGNORECASE)
JS_LOAD = re.compile(
    r"""(?:\bimport\s*\(|\bimportScripts\s*\(|\bfetch\s*\(|\bnew\s+Worker\s*\(|"""
    r"""\.(?:src|href)\s*=|setAttribute\(\s*["'](?:src|href)["']\s*,)\s*"""
    r"""["'`]((?:https?:)?//[^"'`\s]+)""",
    re.IGNORECASE,
)
SUSPECT_HOSTS = re.compile(
    r"""(?:https?:)?//(?:[\w-]+\.)*(?:unpkg\.com|jsdelivr\.net|cdnjs\.cloudflare\.com|"""
    r"""googleapis\.com|gstatic\.com|googletagmanager\.com|google-analytics\.com|plausible\.io|"""
    r"""mathjax\.org|polyfill\.io|hypothes\.is|utteranc\.es|binder|thebe)[^"'`\s]*""",
    re.IGNORECASE,
)
#: URLs that are present in vendored files but never fetched with this book's configuration.
ALLOWED = {
    # MathJax 3.2's speech-rule engine falls back to jsDelivr for its locale maps; it is used only
    # by the accessibility explorer, which is off (mathjax3_config.options.enableMenu = false, no
    # a11y components loaded). The browser test checks that no such request happens.
    ("_static/mathjax/", "https://cdn.jsdelivr.net/npm/speech-rule-engine"),
    ("_static/mathjax/", "https://cdn.jsdelivr.net/npm/sre-mathmaps-ie"),
    ("_static/mathjax/", "https://cdn.jsdelivr.net/npm/wicked-good-xpath"),
    # the "About MathJax" / help entries of the MathJax menu open the project's web site in a new
    # window when clicked (navigation, not a load; the menu is disabled anyway)
    ("_static/mathjax/", "https://www.mathjax.org"),
    # MathJax's CDN loader, shipped in the vendored copy; no page references it (checked below)
    ("_static/mathjax/latest.js", "https://cdnjs.cloudflare.com/ajax/libs/mathjax/"),
    ("_static/mathjax/latest.js", "https://unpkg.com/mathjax@"),
    ("_static/mathjax/latest.js", "https://cdn.jsdelivr.net/npm/mathjax@"),
}


def _allowed(rel: str, url: str) -> bool:
    return any(rel.startswith(prefix) and url.startswith(start) for prefix, start in ALLOWED)


class _LoadCollector(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.loads: list[tuple[int, str, str]] = []
        self._in_script = False
        self._in_style = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        line = self.getpos()[0]
        for name, value in attrs:
            if value is None:
                continue
            if tag in LOAD_TAGS and name in LOAD_ATTRS:
                candidates = [v.split()[0] for v in value.split(",") if v.strip()] if (
                    name == "srcset") else [value]
                self.loads += [(line, f"<{tag} {name}>", c) for c in candidates
                               if ABSOLUTE.match(c)]
            if name == "style":
                self.loads += [(line, f"<{tag} style>", m) for m in CSS_LOAD.findall(value)]
        self._in_script = tag == "script"
        self._in_style = tag == "style"

    def handle_endtag(self, tag: str) -> None:
        self._in_script = self._in_style = False

    def handle_data(self, data: str) -> None:
        line = self.getpos()[0]
        if self._in_script:
            self.loads += [(line, "<script> literal", m) for m in URL_LITERAL.findall(data)]
        elif self._in_style:
            self.loads += [(line, "<style>", m) for m in CSS_LOAD.findall(data)]


def scan_html(text: str) -> list[tuple[int, str, str]]:
    parser = _LoadCollector()
    parser.feed(text)
    parser.close()
    return parser.loads


def _line(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def scan_css(text: str) -> list[tuple[int, str, str]]:
    return [(_line(text, m.start()), "css url/@import", m.group(1))
            for m in CSS_LOAD.finditer(text)]


def scan_js(text: str) -> list[tuple[int, str, str]]:
    found = [(_line(text, m.start()), "js load", m.group(1)) for m in JS_LOAD.finditer(text)]
    found += [(_line(text, m.start()), "js cdn/analytics url", m.group(0))
              for m in SUSPECT_HOSTS.finditer(text)]
    return found


SCANNERS = {".html": scan_html, ".css": scan_css, ".js": scan_js}


def test_scanners_catch_what_they_should():
    html = """<link rel="stylesheet" href="https://fonts.googleapis.com/css?family=Lato">
<script src="//cdn.example.org/x.js"></script><img srcset="a.png 1x, https://x.org/b.png 2x">
<script>const THEBE_JS_URL = "https://unpkg.com/thebe@0.8.2/lib/index.js"</script>
<a href="https://example.org/paper">a plain link is fine</a><img src="_images/fig1.png">
<div style="background: url('https://x.org/bg.png')"></div>"""
    found = [url for _, _, url in scan_html(html)]
    assert found == ["https://fonts.googleapis.com/css?family=Lato", "//cdn.example.org/x.js",
                     "https://x.org/b.png", "https://unpkg.com/thebe@0.8.2/lib/index.js",
                     "https://x.org/bg.png"]
    css = "@import 'https://x.org/a.css';\n.a{background:url(fonts/local.woff)}\n" \
          ".b{src:url(\"https://fonts.gstatic.com/f.woff2\")}\n/* see https://x.org */"
    assert [u for _, _, u in scan_css(css)] == ["https://x.org/a.css",
                                                "https://fonts.gstatic.com/f.woff2"]
    js = ('s.src = "https://x.org/a.js"; fetch(`https://api.x.org/q`); '
          'const ns = "http://www.w3.org/2000/svg"; // https://x.org/docs\n'
          'var u = "https://www.googletagmanager.com/gtag/js";')
    assert [u for _, _, u in scan_js(js)] == ["https://x.org/a.js", "https://api.x.org/q",
                                              "https://www.googletagmanager.com/gtag/js"]


def test_no_file_loads_from_another_host(built_html: Path):
    scanned = {".html": 0, ".css": 0, ".js": 0}
    offending = []
    for path in sorted(built_html.rglob("*")):
        scanner = SCANNERS.get(path.suffix)
        if scanner is None or not path.is_file():
            continue
        rel = path.relative_to(built_html).as_posix()
        scanned[path.suffix] += 1
        text = path.read_text(encoding="utf-8", errors="replace")
        offending += [f"{rel}:{line}: {kind} {url}" for line, kind, url in scanner(text)
                      if not _allowed(rel, url)]
    assert all(scanned.values()), f"nothing scanned for some file type: {scanned}"
    assert not offending, "external loads in the built book:\n" + "\n".join(offending[:50])


def test_mathjax_is_the_local_copy(built_html: Path):
    pages = [p for p in built_html.glob("*.html") if "class=\"math" in p.read_text("utf-8")]
    assert pages, "no page has math"
    for page in pages:
        text = page.read_text("utf-8")
        sources = re.findall(r"""<script[^>]*src="([^"]*tex-chtml\.js[^"]*)\"""", text)
        assert sources and all(s.startswith("_static/mathjax/") for s in sources), (page, sources)
    assert (built_html / "_static" / "mathjax" / "tex-chtml.js").is_file()
    fonts = built_html / "_static" / "mathjax" / "output" / "chtml" / "fonts"
    assert list(fonts.rglob("*.woff")), "MathJax CHTML fonts were not copied next to tex-chtml.js"
    for page in built_html.rglob("*.html"):
        assert "latest.js" not in page.read_text("utf-8"), f"{page} loads MathJax's CDN loader"
