"""The Section V timings: how they are measured, and measured once per book build.

:func:`section5_timings` measures Algorithm 1, one online step of Algorithm 2 on the abstract
system (:func:`abstract_online_run`) and one whole closed loop, as a :class:`Section5Timings`.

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .book_table import Table
from .environment import cpu_model, median_seconds
from .toc import BOOK_DIR

__all__ = ["TIMINGS_ENV", "Section5Timings", "abstract_online_run", "build_timings",
           "clear_build_timings", "includes", "section5_timings", "timings_cache_path"]

#: environment variable that overrides where the build's measurement is kept
TIMINGS_ENV = "HIERSTL_TIMINGS_CACHE"


@dataclass(frozen=True)
class Section5Timings:
    """Wall-clock medians of the Section V computations, in seconds (see :func:`section5_timings`).

    ``online_step`` is one step of Algorithm 2 on the abstract system only (lines 1–3: the
    feasible set, the choice of ``v_k``, ``z_{k+1}``); ``closed_loop`` is a whole
    :meth:`~hierstl.examples.scenario.Scenario.run` (the abstract run, ``n_runs`` concrete
    realizations, their robustness and event times), so ``closed_loop / n_steps`` is *not* the
    online step.

    Attributes
    ----------
    construction : float
        Median seconds of Algorithm 1 (the tTLT construction, offline).
    online_step : float
        Median seconds of one online step of Algorithm 2 on the abstract system.
    closed_loop : float
        Median seconds of one whole closed-loop run of the scenario.
    n_steps : int
        Steps of the scenario's horizon.
    n_runs : int
        Concrete realizations of each closed-loop run.
    """

    construction: float
    online_step: float
    closed_loop: float
    n_steps: int
    n_runs: int

    def table(self) -> Table:
        """The paper's two timings beside ours, with the ratio."""
        rows = [("tTLT construction (Algorithm 1, offline)", "2.4692",
                 f"{self.construction:.4f}", f"{2.4692 / self.construction:.0f}"),
                ("online synthesis, one step (Algorithm 2)", "0.322", f"{self.online_step:.6f}",
                 f"{0.322 / self.online_step:.0f}"),
                (f"closed loop: abstract run + {self.n_runs} realizations ({self.n_steps} steps)",
                 "—", f"{self.closed_loop:.4f}", "—")]
        return Table(("quantity", "paper (s)", "here (s)", "paper / here"), rows,
                     title="Section V timings (medians on the build machine)")


def abstract_online_run(scenario: Any, controller: Any, n_steps: int | None = None) -> Any:
    """Lines 1–3 of Algorithm 2 along the abstract trajectory only; returns the last ``z``.

    Parameters
    ----------
    scenario : Scenario
        Supplies ``z0``, the abstract system and the default number of steps.
    controller : HierarchicalController
        The controller whose ``synthesizer`` chooses the abstract inputs.
    n_steps : int, optional
        Number of steps (default ``scenario.n_steps``).

    Returns
    -------
    numpy.ndarray
        The abstract state after the last step.
    """
    syn = controller.synthesizer
    z = np.asarray(scenario.z0, float)
    progress = syn.initial_progress(z)
    for k in range(scenario.n_steps if n_steps is None else n_steps):
        v, progress, _ = syn.step(z, k, progress)
        z = scenario.abstract.g(z, v)
    return z


def section5_timings(scenario: Any = None, *, repeat: int = 5, n_runs: int = 100
                     ) -> Section5Timings:
    """Time Algorithm 1, one online step and the closed loop of Section V (medians).

    Parameters
    ----------
    scenario : Scenario, optional
        The scenario to time (default :func:`hierstl.examples.section5`).
    repeat : int, default 5
        Timed repeats of each computation (the median is taken).
    n_runs : int, default 100
        Concrete realizations of the closed-loop run.

    Returns
    -------
    Section5Timings

    Raises
    ------
    ValueError
        If ``repeat`` is not a positive integer.
    """
    if scenario is None:
        from hierstl.examples import section5

        scenario = section5()
    controller = scenario.controller(scenario.initialize())
    construction = median_seconds(scenario.initialize, repeat=repeat)
    online = median_seconds(lambda: abstract_online_run(scenario, controller),
                            repeat=repeat) / scenario.n_steps
    loop = median_seconds(lambda: scenario.run(n_runs=n_runs, seed=0, controller=controller),
                          repeat=repeat)
    return Section5Timings(construction, online, loop, scenario.n_steps, n_runs)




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
