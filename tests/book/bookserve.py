"""Helpers for the tests of the built book: page list, local server handler, headless Chromium.

Chromium is driven through the DevTools protocol over a pipe (``--remote-debugging-pipe``:
JSON messages separated by NUL bytes on file descriptors 3 and 4), so the tests need only the
standard library and the Debian ``chromium`` package (``make chromium``).
"""

from __future__ import annotations

import base64
import http.server
import json
import os
import select
import subprocess
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
BUILD_HTML = REPO / "book" / "_build" / "html"
SCREENSHOTS = REPO / "book" / "_build" / "screenshots"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
#: DevTools events the tests look at (everything else is dropped as it arrives).
KEPT_EVENTS = {"Network.requestWillBeSent", "Network.responseReceived", "Network.loadingFailed",
               "Runtime.exceptionThrown", "Page.loadEventFired"}
#: index.html only redirects to the root page.
SKIPPED_PAGES = {"index.html"}


def book_pages(html_dir: Path) -> list[Path]:
    """Every page of the book: chapters, API pages, and Sphinx's index, module index, search."""
    pages = []
    for path in sorted(html_dir.rglob("*.html")):
        rel = path.relative_to(html_dir)
        if rel.parts[0] in {"_static", "_sources", "_images"} or str(rel) in SKIPPED_PAGES:
            continue
        pages.append(path)
    return pages


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass


class DevToolsError(RuntimeError):
    """A DevTools command failed or timed out."""


class Chromium:
    """Minimal DevTools-protocol client for one headless Chromium over a pipe."""

    def __init__(self, binary: str, profile: Path) -> None:
        cmd_read, self._cmd_write = os.pipe()
        self._out_read, out_write = os.pipe()

        def wire_fds() -> None:  # runs in the child: Chromium reads fd 3, writes fd 4
            a, b = os.dup(cmd_read), os.dup(out_write)
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [
            binary, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
            "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--disable-dev-shm-usage", "--hide-scrollbars",
            "--mute-audio", f"--user-data-dir={profile}", "--remote-debugging-pipe",
            # any host other than the local server resolves to nothing: an external load cannot
            # succeed even by accident, and it still shows up in the request log
            "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
            "about:blank",
        ]
        self.proc = subprocess.Popen(
            args, preexec_fn=wire_fds, pass_fds=(3, 4), stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        os.close(cmd_read)
        os.close(out_write)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict[str, Any]] = []

    # -- transport -----------------------------------------------------------------------
    def _read_message(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise DevToolsError("timed out waiting for Chromium")
            ready, _, _ = select.select([self._out_read], [], [], remaining)
            if not ready:
                continue
            data = os.read(self._out_read, 1 << 20)
            if not data:
                raise DevToolsError(f"Chromium closed the pipe (exit code {self.proc.poll()})")
            self._buffer += data
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def send(self, method: str, params: dict[str, Any] | None = None,
             session: str | None = None, timeout: float = 30.0) -> dict[str, Any]:
        """Send a command and wait for its result (events received meanwhile are kept)."""
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method,
                                   "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._cmd_write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise DevToolsError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if reply.get("method") in KEPT_EVENTS:
                self.events.append(reply)

    def wait_event(self, method: str, session: str, timeout: float = 30.0) -> dict[str, Any]:
        """Wait for an event (already received ones are consumed first)."""
        deadline = time.monotonic() + timeout
        while True:
            for i, event in enumerate(self.events):
                if event["method"] == method and event.get("sessionId") == session:
                    return self.events.pop(i)
            reply = self._read_message(deadline)
            if reply.get("method") in KEPT_EVENTS:
                self.events.append(reply)

    # -- page helpers --------------------------------------------------------------------
    def new_page(self, width: int = 1280, height: int = 900) -> str:
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"]
        for domain in ("Page", "Network", "Runtime"):
            self.send(f"{domain}.enable", session=session)
        self.send("Emulation.setDeviceMetricsOverride", {"width": width, "height": height,
                  "deviceScaleFactor": 1, "mobile": False}, session=session)
        return session

    def navigate(self, session: str, url: str, timeout: float = 30.0) -> None:
        self.events = [e for e in self.events if e.get("sessionId") != session
                       or e["method"] != "Page.loadEventFired"]
        result = self.send("Page.navigate", {"url": url}, session=session)
        if result.get("errorText"):
            raise DevToolsError(f"navigating to {url}: {result['errorText']}")
        self.wait_event("Page.loadEventFired", session, timeout)

    def evaluate(self, session: str, expression: str, timeout: float = 30.0) -> Any:
        result = self.send("Runtime.evaluate", {"expression": expression, "awaitPromise": True,
                           "returnByValue": True, "timeout": int(timeout * 1000)},
                           session=session, timeout=timeout + 5)
        if "exceptionDetails" in result:
            raise DevToolsError(f"evaluating {expression[:60]!r}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, session: str, path: Path) -> Path:
        data = self.send("Page.captureScreenshot", {"format": "png"}, session=session)["data"]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data))
        return path

    def requested_urls(self, session: str | None = None) -> list[str]:
        return [e["params"]["request"]["url"] for e in self.events
                if e["method"] == "Network.requestWillBeSent"
                and (session is None or e.get("sessionId") == session)]

    def failed_responses(self) -> list[tuple[str, str]]:
        """``(url, reason)`` of every response with HTTP status >= 400 or a failed load."""
        urls = {e["params"]["requestId"]: e["params"]["request"]["url"] for e in self.events
                if e["method"] == "Network.requestWillBeSent"}
        failed = [(e["params"]["response"]["url"], str(e["params"]["response"]["status"]))
                  for e in self.events if e["method"] == "Network.responseReceived"
                  and e["params"]["response"]["status"] >= 400]
        failed += [(urls.get(e["params"]["requestId"], "?"), e["params"].get("errorText", ""))
                   for e in self.events if e["method"] == "Network.loadingFailed"
                   and not e["params"].get("canceled")]
        return failed

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=5)
        except (DevToolsError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
        os.close(self._cmd_write)
        os.close(self._out_read)
