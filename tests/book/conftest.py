"""Fixtures for the tests of the built book: the HTML tree, a local server, headless Chromium."""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from bookserve import BUILD_HTML, CHROMIUM, Chromium, QuietHandler, book_pages


@pytest.fixture(scope="session")
def built_html() -> Path:
    """The built HTML book; fails (does not skip) when it has not been built."""
    if not (BUILD_HTML / "index.html").is_file() or not book_pages(BUILD_HTML):
        pytest.fail(
            f"the built book is missing: {BUILD_HTML}/index.html not found. "
            "Run `make book` first (the Makefile's `test` target does it before this test).",
            pytrace=False,
        )
    return BUILD_HTML


@pytest.fixture(scope="session")
def book_url(built_html: Path) -> Iterator[str]:
    """Serve the built book on 127.0.0.1 (random free port) from a background thread."""
    handler = functools.partial(QuietHandler, directory=str(built_html))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


@pytest.fixture(scope="session")
def chromium() -> Iterator[Chromium]:
    """A headless Chromium (fails with instructions if it is not installed)."""
    binary = CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium")
    if not binary:
        pytest.fail(f"Chromium not found at {CHROMIUM}: run `make chromium` (installs Debian's "
                    "chromium with apt-get) or set CHROMIUM=/path/to/chromium", pytrace=False)
    profile = Path(tempfile.mkdtemp(prefix="hierstl-chromium-"))
    browser = Chromium(binary, profile)
    try:
        browser.send("Browser.getVersion", timeout=60)
        yield browser
    finally:
        browser.close()
        shutil.rmtree(profile, ignore_errors=True)
