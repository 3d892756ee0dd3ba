"""Where and with what a result was computed: timings (:func:`median_seconds`), the machine, the
installed versions, the commit and the build date, all read at build time."""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import os
import platform
import subprocess
import timeit
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hierstl._validation import integer_at_least

from .book_table import Table

__all__ = [
    "PAPER_MACHINE",
    "build_table",
    "cpu_model",
    "git_commit",
    "machine_table",
    "median_seconds",
    "memory_gib",
    "package_versions",
    "versions_table",
]

# --------------------------------------------------------------------------------------------
# timings and the machine
# --------------------------------------------------------------------------------------------


def median_seconds(fn: Callable[[], Any], *, repeat: int = 5, number: int = 1) -> float:
    """Median wall-clock seconds of one call of ``fn``.

    Parameters
    ----------
    fn
        Called without arguments.
    repeat
        Number of timed repeats (the median is taken over them).
    number
        Calls per repeat (their mean is one sample).

    Returns
    -------
    float
        Seconds per call.

    Raises
    ------
    ValueError
        If ``repeat`` or ``number`` is not a positive integer.
    TypeError
        If ``fn`` is not callable.
    """
    if not callable(fn):
        raise TypeError(f"fn: expected a callable, got {type(fn).__name__}")
    integer_at_least(repeat, "repeat", 1)
    integer_at_least(number, "number", 1)
    samples = timeit.repeat(fn, repeat=repeat, number=number)
    return float(np.median(samples)) / number


def _proc_field(path: str, key: str) -> str | None:
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                if line.startswith(key):
                    return line.split(":", 1)[1].strip()
    except OSError:
        return None
    return None


def cpu_model() -> str:
    """The processor's model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    return _proc_field("/proc/cpuinfo", "model name") or platform.processor() or "unknown"


def memory_gib() -> float:
    """Total memory in GiB (``/proc/meminfo``); ``nan`` where it cannot be read."""
    text = _proc_field("/proc/meminfo", "MemTotal")
    if not text:
        return float("nan")
    return int(text.split()[0]) / 2**20


#: The machine of the paper's timings (Section V of the paper).
PAPER_MACHINE = ("paper", "Dell laptop, Windows 10", "Intel i7-6600U CPU @ 2.80 GHz", "16",
                 "Matlab R2018b")


def machine_table() -> Table:
    """The paper's machine beside this one (system, processor and cores, memory, software)."""
    import hierstl

    here = ("this book", f"{platform.system()} {platform.release()} ({platform.machine()})",
            f"{cpu_model()}, {os.cpu_count()} logical cores", f"{memory_gib():.1f}",
            f"Python {platform.python_version()}, NumPy {np.__version__}, "
            f"hierstl {hierstl.__version__}")
    return Table(("", "system", "processor", "memory (GiB)", "software"), (PAPER_MACHINE, here),
                 title="The machine of the paper's timings and the one that built this book")


# --------------------------------------------------------------------------------------------
# build information
# --------------------------------------------------------------------------------------------


def package_versions(names: Iterable[str]) -> dict[str, str]:
    """Installed version of each distribution (``"not installed"`` if absent).

    Parameters
    ----------
    names : iterable of str
        Distribution names (as on PyPI).

    Returns
    -------
    dict of str to str
        Version by name.
    """
    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _requirement_names(path: Path) -> list[str]:
    names = []
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or line.startswith("-"):
            continue
        for sep in ("[", "=", "<", ">", "!", "~", ";", " "):
            line = line.split(sep, 1)[0]
        names.append(line.strip())
    return names


def git_commit(directory: str | Path | None = None) -> str:
    """``git describe``-style commit of ``directory`` (default: the hierstl source tree).

    Returns the full hash, with ``+ local changes`` when the work tree differs from it, or
    ``"unknown (not a git checkout)"``.

    Parameters
    ----------
    directory : str or pathlib.Path, optional
        A directory inside the git work tree; default the parent of the ``hierstl`` package.

    Returns
    -------
    str
    """
    import hierstl

    where = Path(directory) if directory is not None else Path(hierstl.__file__).parents[1]
    try:
        head = subprocess.run(["git", "-C", str(where), "rev-parse", "HEAD"], check=True,
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(where), "status", "--porcelain",
                                "--untracked-files=no"], check=True, capture_output=True,
                               text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown (not a git checkout)"
    return head + (" + local changes" if dirty else "")


def versions_table(requirements: str | Path | None = None,
                   extra: Sequence[str] = ("jupyter-book", "myst-nb", "sphinx",
                                           "sphinxcontrib-bibtex", "nbval")) -> Table:
    """Installed versions of every pinned dependency (``environment/requirements.txt``) and tools.

    Parameters
    ----------
    requirements
        A pip requirements file; default the repository's ``environment/requirements.txt``.
    extra
        More distributions to list (the book's tools).
    """
    import hierstl

    path = (Path(requirements) if requirements is not None
            else Path(hierstl.__file__).parents[1] / "environment" / "requirements.txt")
    names = list(dict.fromkeys([*(_requirement_names(path) if path.is_file() else []), *extra]))
    versions = package_versions(names)
    rows = [("Python", platform.python_version())] + sorted(versions.items(),
                                                            key=lambda kv: kv[0].lower())
    return Table(("package", "installed version"), rows, title="Versions as installed")


def build_table(seeds: Mapping[str, str]) -> Table:
    """Commit, build date (UTC) and the seeds the chapters use.

    Parameters
    ----------
    seeds : Mapping of str to str
        Seed value by what it seeds (one row each).

    Returns
    -------
    Table
    """
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    rows = [("commit", git_commit()), ("built", now),
            ("PYTHONHASHSEED", os.environ.get("PYTHONHASHSEED", "not set"))]
    rows += [(f"seed: {k}", v) for k, v in seeds.items()]
    return Table(("", ""), rows, title="This build")
