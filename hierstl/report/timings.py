"""The Section V timings of one book build: measured once, quoted everywhere from one file.

Several chapters quote the cost of Algorithm 1 and of one online step. Measured in each chapter
they came out as three different numbers for one quantity (a shared machine is noisy), so the
book measures them **once per build** with :func:`build_timings` and every chapter reads that
one measurement:

* the first call of a build measures :func:`hierstl.report.section5_timings` and writes the
  result to a JSON file (:func:`timings_cache_path`);
* later calls — other notebooks, other kernels of the same build — read the file instead of
  measuring again, as long as it was written by the same library source on the same machine;
* the book's Sphinx extension (``book/_ext/hierstl_assets.py``) deletes the file when a build
  starts, so each build measures afresh.

What each number includes is said by :func:`includes` (the text the chapters print beside it).
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import tempfile
from pathlib import Path
from typing import Any

from .chapters import Section5Timings, section5_timings
from .environment import cpu_model
from .toc import BOOK_DIR

__all__ = ["TIMINGS_ENV", "build_timings", "clear_build_timings", "includes",
           "timings_cache_path"]

#: environment variable that overrides where the build's measurement is kept
TIMINGS_ENV = "HIERSTL_TIMINGS_CACHE"



def includes(timings: Section5Timings) -> dict[str, str]:
    """What each measured quantity includes, to be quoted beside the number wherever it is shown.

    Parameters
    ----------
    timings : Section5Timings
        The measurement (its horizon and number of realizations enter the text).

    Returns
    -------
    dict of str to str
        One sentence fragment per field: ``construction``, ``online_step``, ``closed_loop``.
    """
    return {
        "construction": "Algorithm 1: tightening φ by ε and building the whole tTLT of "
                        "Section V on Σ′₁, in a warm process (median of repeated builds)",
        "online_step": "one step of Algorithm 2 on the abstract system only — the feasible set "
                       "𝕌(z, k), the choice of v and the next abstract state — averaged over "
                       f"the {timings.n_steps} steps of one abstract run",
        "closed_loop": f"one whole closed loop: the abstract run, {timings.n_runs} concrete "
                       "realizations, their robustness and event times",
    }


def _source_key() -> str:
    """A digest of the library's source files, the machine and the Python version."""
    digest = hashlib.sha256()
    package = Path(__file__).resolve().parents[1]
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    digest.update(f"{cpu_model()}|{platform.python_version()}".encode())
    return digest.hexdigest()[:16]


def timings_cache_path() -> Path:
    """Where the build's measurement is kept.

    Returns
    -------
    pathlib.Path
        ``$HIERSTL_TIMINGS_CACHE`` if set; else ``book/_build/hierstl-build-timings.json`` in a
        source checkout (each worktree its own); else a file in the temporary folder named
        after the library's source digest.
    """
    env = os.environ.get(TIMINGS_ENV)
    if env:
        return Path(env)
    if BOOK_DIR.is_dir():
        return BOOK_DIR / "_build" / "hierstl-build-timings.json"
    return Path(tempfile.gettempdir()) / f"hierstl-build-timings-{_source_key()}.json"


def clear_build_timings() -> None:
    """Forget the previous build's measurement (called when a book build starts)."""
    timings_cache_path().unlink(missing_ok=True)


def _read(path: Path, key: str) -> Section5Timings | None:
    try:
        data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if data.get("key") != key:
        return None
    return Section5Timings(**data["timings"])


def build_timings(*, repeat: int = 5) -> Section5Timings:
    """The Section V timings of this build: measured on the first call, then read back.

    Parameters
    ----------
    repeat : int, default 5
        Timed repeats of each computation when it is measured (the median is kept).

    Returns
    -------
    Section5Timings
        Medians in seconds of Algorithm 1, one online step and one closed loop.
    """
    path, key = timings_cache_path(), _source_key()
    cached = _read(path, key)
    if cached is not None:
        return cached
    measured = section5_timings(repeat=repeat)
    record = {"key": key, "timings": {name: getattr(measured, name) for name in
                                      ("construction", "online_step", "closed_loop", "n_steps",
                                       "n_runs")}}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(record), encoding="utf-8")
    tmp.replace(path)
    return measured
