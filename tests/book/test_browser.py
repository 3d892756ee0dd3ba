"""The built book in a real browser: figures load, math is typeset, nothing is fetched off-host.

Serves ``book/_build/html`` on 127.0.0.1, opens every page of the book in headless Chromium
(DevTools protocol over a pipe, see ``conftest.py``) and keeps a screenshot of each page under
``book/_build/screenshots/``. Run after ``make book`` (``make browser-test``); a missing build
fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from bookserve import SCREENSHOTS, Chromium, book_pages

pytestmark = pytest.mark.browser

MATHJAX_READY = """
(async () => {
  if (!window.MathJax) { return "no MathJax"; }
  if (!(MathJax.startup && MathJax.startup.promise)) { return "MathJax not started"; }
  await MathJax.startup.promise;
  return "ok";
})()
"""

PAGE_STATE = """
(async () => {
  const images = Array.from(document.images);
  for (const img of images) { img.loading = "eager"; }
  await Promise.all(images.map(img => img.decode().catch(() => null)));
  const math = Array.from(document.querySelectorAll("span.math, div.math"));
  return {
    images: images.map(img => ({src: img.currentSrc || img.src, width: img.naturalWidth,
                                 complete: img.complete})),
    math: math.length,
    untypeset: math.filter(el => !el.querySelector("mjx-container"))
                   .map(el => el.textContent.slice(0, 80)),
    containers: document.querySelectorAll("mjx-container").length,
    errors: Array.from(document.querySelectorAll("mjx-merror"))
                 .map(el => el.textContent.slice(0, 80)),
    title: document.title,
  };
})()
"""


@dataclass
class PageReport:
    page: str
    mathjax: str
    images: list[dict]
    math: int
    untypeset: list[str]
    containers: int
    tex_errors: list[str]
    js_exceptions: list[str] = field(default_factory=list)
    screenshot: Path | None = None


@pytest.fixture(scope="module")
def reports(built_html: Path, book_url: str, chromium: Chromium) -> list[PageReport]:
    session = chromium.new_page()
    out = []
    for path in book_pages(built_html):
        rel = path.relative_to(built_html).as_posix()
        chromium.navigate(session, book_url + rel)
        mathjax = chromium.evaluate(session, MATHJAX_READY, timeout=60)
        state = chromium.evaluate(session, PAGE_STATE, timeout=60)
        exceptions = [e["params"]["exceptionDetails"].get("text", "")
                      + " " + str(e["params"]["exceptionDetails"].get("exception", {})
                                  .get("description", ""))[:200]
                      for e in chromium.events
                      if e["method"] == "Runtime.exceptionThrown" and e.get("sessionId") == session]
        chromium.events = [e for e in chromium.events if e["method"] != "Runtime.exceptionThrown"]
        shot = chromium.screenshot(session, SCREENSHOTS / (rel.replace("/", "__")[:-5] + ".png"))
        out.append(PageReport(rel, mathjax, state["images"], state["math"], state["untypeset"],
                              state["containers"], state["errors"], exceptions, shot))
    return out


def test_every_page_was_opened(built_html, reports):
    assert [r.page for r in reports] == [p.relative_to(built_html).as_posix()
                                         for p in book_pages(built_html)]
    assert any(r.page == "intro.html" for r in reports)


def test_every_image_loads(reports):
    broken = [(r.page, img["src"]) for r in reports for img in r.images
              if not img["complete"] or img["width"] <= 0]
    assert not broken, f"images that did not load (naturalWidth 0): {broken}"
    assert sum(len(r.images) for r in reports) > 0, "no page of the book has an image"


def test_math_is_typeset_by_the_local_mathjax(reports):
    with_math = [r for r in reports if r.math]
    assert with_math, "no page of the book contains math"
    problems = {r.page: r.mathjax for r in with_math if r.mathjax != "ok"}
    assert not problems, f"MathJax did not start: {problems}"
    untypeset = {r.page: r.untypeset[:3] for r in with_math if r.untypeset}
    assert not untypeset, f"math left as TeX source: {untypeset}"
    assert all(r.containers >= r.math for r in with_math)
    tex_errors = {r.page: r.tex_errors for r in reports if r.tex_errors}
    assert not tex_errors, f"TeX errors rendered by MathJax: {tex_errors}"


def test_no_request_leaves_the_local_server(reports, chromium, book_url):
    host = urlsplit(book_url).netloc
    urls = chromium.requested_urls()
    assert urls, "no request was recorded"
    external = sorted({u for u in urls if urlsplit(u).scheme in {"http", "https", "ws", "wss"}
                       and urlsplit(u).netloc != host})
    assert not external, f"pages requested resources from other hosts: {external}"
    assert any(urlsplit(u).path.endswith("/_static/mathjax/tex-chtml.js") for u in urls)


def test_every_local_resource_is_served(reports, chromium):
    failed = chromium.failed_responses()
    assert not failed, f"resources that failed to load (url, status or error): {failed}"


def test_no_javascript_exceptions(reports):
    thrown = {r.page: r.js_exceptions for r in reports if r.js_exceptions}
    assert not thrown, f"uncaught JavaScript exceptions: {thrown}"


def test_screenshots_are_kept(reports):
    for r in reports:
        assert r.screenshot is not None and r.screenshot.is_file()
        assert r.screenshot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert r.screenshot.stat().st_size > 5000, f"{r.screenshot} looks blank"
