"""Every figure the notebooks make reaches its page, as a loading image in a captioned figure.

For each chapter notebook ``book/<name>.ipynb`` the test counts the figures made by executing it:

* the image outputs of the executed copy that Jupyter Book writes to
  ``book/_build/jupyter_execute/<name>.ipynb``;
* plus every ``<Figure size …>`` text repr there (a figure that was made but not rendered: the
  kernel ran without a backend able to draw it);
* and never fewer than the image outputs stored in the committed ``book/<name>.ipynb`` (a figure
  that the stored notebook shows but the build's execution lost is a missing figure too).

It then opens ``book/_build/html/<name>.html`` in headless Chromium and counts the images inside
cell outputs whose ``naturalWidth > 0`` (decoded, loading). The two counts must agree, no page may
show a ``<Figure size …>`` text, and every image of a chapter must sit in a ``<figure>`` with a
non-empty caption (myst-nb's ``mystnb.figure`` cell metadata or a ``{figure}`` directive).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import pytest
from bookserve import BUILD_HTML, REPO, Chromium

pytestmark = pytest.mark.browser

BOOK = REPO / "book"
EXECUTED = BOOK / "_build" / "jupyter_execute"
FIGURE_REPR = re.compile(r"<\w*Figure size [0-9.]+x[0-9.]+ with \d+ Axes>")
IMAGE_TYPES = ("image/png", "image/svg+xml", "image/jpeg")

PAGE_FIGURES = """
(async () => {
  const main = document.querySelector("main") || document.body;
  const images = Array.from(main.querySelectorAll("img"));
  for (const img of images) { img.loading = "eager"; }
  await Promise.all(images.map(img => img.decode().catch(() => null)));
  const describe = img => {
    const fig = img.closest("figure");
    const cap = fig ? fig.querySelector("figcaption") : null;
    return {src: img.getAttribute("src"), width: img.naturalWidth,
            in_output: !!img.closest(".cell_output, .output"),
            caption: cap ? cap.textContent.trim().replace(/\\s+/g, " ") : null};
  };
  return {images: images.map(describe), text: main.innerText};
})()
"""


def chapter_notebooks() -> list[Path]:
    return sorted(p for p in BOOK.glob("*.ipynb"))


def _outputs(path: Path) -> list[dict]:
    nb = json.loads(path.read_text(encoding="utf-8"))
    return [o for c in nb["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])]


def _text_of(output: dict) -> str:
    parts = [output.get("text", "")]
    parts += [output.get("data", {}).get("text/plain", "")]
    return "".join("".join(p) if isinstance(p, list) else p for p in parts)


def count_notebook_figures(path: Path) -> tuple[int, int]:
    """``(images, figure text reprs)`` among the outputs of one notebook."""
    outputs = _outputs(path)
    has_image = [any(t in o.get("data", {}) for t in IMAGE_TYPES) for o in outputs]
    # an image output carries the repr as its text/plain alternative: only bare reprs count
    reprs = sum(len(FIGURE_REPR.findall(_text_of(o)))
                for o, image in zip(outputs, has_image, strict=True) if not image)
    return sum(has_image), reprs


def test_count_notebook_figures_sees_images_and_reprs(tmp_path):
    nb = {"cells": [
        {"cell_type": "code", "outputs": [{"output_type": "display_data",
                                           "data": {"image/png": "iVBOR", "text/plain":
                                                    "<Figure size 640x480 with 1 Axes>"}}]},
        {"cell_type": "code", "outputs": [{"output_type": "execute_result", "data": {
            "text/plain": "<Figure size 640x520 with 1 Axes>"}}]},
        {"cell_type": "markdown", "source": "<Figure size 1x1 with 1 Axes>"},
    ], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    path = tmp_path / "n.ipynb"
    path.write_text(json.dumps(nb))
    assert count_notebook_figures(path) == (1, 1)


@dataclass
class ChapterFigures:
    name: str
    stored: int
    executed: int
    unrendered: int
    page_images: list[dict]
    page_text: str

    @property
    def made(self) -> int:
        """Figures made by executing the notebook (rendered or not), at least the stored ones."""
        return max(self.stored, self.executed + self.unrendered)

    @property
    def loading_output_images(self) -> int:
        return sum(1 for img in self.page_images if img["in_output"] and img["width"] > 0)


@pytest.fixture(scope="module")
def chapters(built_html: Path, book_url: str, chromium: Chromium) -> list[ChapterFigures]:
    session = chromium.new_page()
    out = []
    for nb in chapter_notebooks():
        executed = EXECUTED / nb.name
        if not executed.is_file():
            pytest.fail(f"{executed} missing: the book build did not execute {nb.name}",
                        pytrace=False)
        stored, _ = count_notebook_figures(nb)
        images, reprs = count_notebook_figures(executed)
        page = f"{nb.stem}.html"
        assert (BUILD_HTML / page).is_file(), f"{page} was not built"
        chromium.navigate(session, book_url + page)
        state = chromium.evaluate(session, PAGE_FIGURES, timeout=60)
        out.append(ChapterFigures(nb.stem, stored, images, reprs, state["images"], state["text"]))
    summary = "; ".join(f"{c.name}: made {c.made}, on page {c.loading_output_images}"
                        for c in out)
    print(f"\nfigures per chapter: {summary}")
    return out


def test_every_chapter_is_checked(chapters):
    assert [c.name for c in chapters] == [p.stem for p in chapter_notebooks()]
    assert sum(c.made for c in chapters) > 0, "no notebook makes a figure"


def test_every_figure_made_reaches_its_page(chapters):
    missing = {c.name: f"{c.made} made, {c.loading_output_images} loading on the page"
               for c in chapters if c.loading_output_images != c.made}
    assert not missing, f"figures missing from the HTML: {missing}"


def test_no_figure_is_left_as_text(chapters):
    unrendered = {c.name: c.unrendered for c in chapters if c.unrendered}
    assert not unrendered, f"figures executed to a '<Figure size …>' text repr: {unrendered}"
    on_page = {c.name: FIGURE_REPR.findall(c.page_text) for c in chapters
               if FIGURE_REPR.search(c.page_text)}
    assert not on_page, f"pages showing a figure's text repr: {on_page}"


def test_no_image_is_broken(chapters):
    broken = {c.name: [i["src"] for i in c.page_images if i["width"] <= 0] for c in chapters}
    broken = {k: v for k, v in broken.items() if v}
    assert not broken, f"images that do not load (naturalWidth 0): {broken}"


def test_every_figure_is_captioned(chapters):
    bare = {c.name: [i["src"] for i in c.page_images if not i["caption"]] for c in chapters}
    bare = {k: v for k, v in bare.items() if v}
    assert not bare, f"images outside a <figure> with a caption: {bare}"


def test_figure_numbers_are_not_mistaken_for_the_papers():
    """Figures are numbered by chapter (Fig. 6.2): none reads like the paper's Figs. 1–4."""
    overview = (BUILD_HTML / "overview.html").read_text(encoding="utf-8")
    caption = re.search(r"<figcaption>(.*?)</figcaption>", overview, re.S)
    assert caption, "the overview's block diagram has no caption"
    number = re.search(r'class="caption-number">([^<]*)<', caption.group(1))
    assert number is None or not re.fullmatch(r"Fig\. 1\s*", number.group(1)), (
        f"the overview's block diagram is numbered {number.group(1)!r}, like the paper's Fig. 1")
