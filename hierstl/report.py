"""Tables, timings and build information for the book (and anyone reporting on hierstl).

The notebooks of the book stay thin: what they need more than once, or what is more than a few
lines, lives here, where it is tested.

* :class:`Table` — a small immutable table that renders as an HTML table in Jupyter
  (``_repr_html_``) and as aligned text elsewhere; cells may be :class:`Link` objects.
* Timing helpers: :func:`median_seconds` (median of repeated wall-clock runs), and the machine:
  :func:`cpu_model`, :func:`memory_gib`, :func:`machine_table`.
* Build information: :func:`package_versions`, :func:`git_commit`, :func:`versions_table`.
* Recomputations the chapters used to do inline: :func:`inscribed_polygon_bounds` (the error
  bound of the inscribed-polygon tubes of Example 4.1), :func:`rtamt_box_formula` /
  :func:`rtamt_robustness` (the rtamt cross-check of the STL chapter), :func:`entering_leaving`
  (the times of the paper's Fig. 2), :func:`open_loop_disturbance_spread` (Definition 4.2 read
  literally) and :func:`findings` (every claim of the paper checked in the book, in one table).

Nothing here is a typed-in result: every number is computed from the public API when called.
"""

from __future__ import annotations

import datetime as _dt
import html
import importlib.metadata
import os
import platform
import subprocess
import timeit
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "ConstructionGrowth",
    "InputSetTradeoff",
    "Link",
    "Section5Timings",
    "Table",
    "abstract_online_run",
    "build_table",
    "closed_loop_table",
    "construction_growth",
    "cpu_model",
    "definition42_readings",
    "design_table",
    "entering_leaving",
    "findings",
    "git_commit",
    "input_set_tradeoff",
    "inscribed_polygon_bounds",
    "inscribed_tube_check",
    "lipschitz_counterexample",
    "machine_table",
    "median_seconds",
    "memory_gib",
    "open_loop_disturbance_spread",
    "package_versions",
    "perturbations_within",
    "relation_monte_carlo",
    "rtamt_box_formula",
    "rtamt_robustness",
    "runs_from_starts",
    "section5_timings",
    "sweep_table",
    "versions_table",
]


# --------------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Link:
    """A table cell that links to a page of the book (``href`` relative to the page)."""

    text: str
    href: str

    def __str__(self) -> str:
        return self.text


def _cell_text(value: Any) -> str:
    return str(value)


def _cell_html(value: Any) -> str:
    if isinstance(value, Link):
        return f'<a href="{html.escape(value.href)}">{html.escape(value.text)}</a>'
    return html.escape(str(value))


@dataclass(frozen=True)
class Table:
    """An immutable table: column names and rows of cells (strings, numbers or :class:`Link`).

    Parameters
    ----------
    columns
        Column names.
    rows
        One sequence of cells per row, each of ``len(columns)``.
    title
        Shown above the table (HTML caption; first line of the text form).

    Raises
    ------
    ValueError
        If a row does not have one cell per column.
    """

    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    title: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", tuple(str(c) for c in self.columns))
        object.__setattr__(self, "rows", tuple(tuple(r) for r in self.rows))
        if not self.columns:
            raise ValueError("columns: a table needs at least one column")
        for i, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise ValueError(f"rows[{i}]: has {len(row)} cells, expected {len(self.columns)}"
                                 f" (columns {list(self.columns)})")

    def column(self, name: str) -> tuple[Any, ...]:
        """The cells of one column.

        Raises
        ------
        KeyError
            If there is no column ``name``.
        """
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns are {list(self.columns)}")
        i = self.columns.index(name)
        return tuple(r[i] for r in self.rows)

    def __str__(self) -> str:
        cells = [list(self.columns)] + [[_cell_text(c) for c in r] for r in self.rows]
        widths = [max(len(line) for row in cells for line in row[j].split("\n"))
                  for j in range(len(self.columns))]
        lines = [self.title] if self.title else []
        for n, row in enumerate(cells):
            lines.append(" | ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
            if n == 0:
                lines.append("-+-".join("-" * w for w in widths))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return str(self)

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{html.escape(c)}</th>" for c in self.columns)
        body = "".join("<tr>" + "".join(f"<td>{_cell_html(c)}</td>" for c in r) + "</tr>"
                       for r in self.rows)
        caption = f"<caption>{html.escape(self.title)}</caption>" if self.title else ""
        return (f'<table class="hierstl-table">{caption}<thead><tr>{head}</tr></thead>'
                f"<tbody>{body}</tbody></table>")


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
    for name, value in (("repeat", repeat), ("number", number)):
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise ValueError(f"{name}: expected a positive integer, got {value!r}")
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
    """Installed version of each distribution (``"not installed"`` if absent)."""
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
    """Commit, build date (UTC) and the seeds the chapters use."""
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    rows = [("commit", git_commit()), ("built", now),
            ("PYTHONHASHSEED", os.environ.get("PYTHONHASHSEED", "not set"))]
    rows += [(f"seed: {k}", v) for k, v in seeds.items()]
    return Table(("", ""), rows, title="This build")


# --------------------------------------------------------------------------------------------
# recomputations of the chapters
# --------------------------------------------------------------------------------------------


def inscribed_polygon_bounds(radius: float, input_radius: float, *, gain: float = 3.0,
                             window: tuple[int, int] = (5, 10), vertices: int = 64
                             ) -> np.ndarray:
    """Hausdorff error bound of the inscribed-polygon tube of ``G_[a,b](‖y‖ ≤ radius)``.

    Example 4.1's general construction replaces the balls of radius ``radius`` (the predicate)
    and ``input_radius`` (the input set) by inscribed ``vertices``-gons, whose Hausdorff error is
    ``e = r(1 − cos(π/vertices))``. Through ``x⁺ = gain·x + u`` the error propagates backward as
    ``e_s = (e_{s+1} + e_U)/gain``, and inside the window it is at least ``e_Y`` again.

    Returns
    -------
    numpy.ndarray
        ``e_s`` for ``s = 0 … b``: every polygon of the tube must contain the exact ball shrunk by
        ``e_s``.
    """
    a, b = window
    if not 0 <= a <= b:
        raise ValueError(f"window: expected 0 <= a <= b, got {window!r}")
    if gain <= 0:
        raise ValueError(f"gain: expected > 0, got {gain!r}")
    if radius <= 0 or input_radius <= 0:
        raise ValueError(f"radius, input_radius: expected > 0, got {radius!r}, {input_radius!r}")
    e_y = radius * (1 - np.cos(np.pi / vertices))
    e_u = input_radius * (1 - np.cos(np.pi / vertices))
    bound = np.zeros(b + 1)
    bound[b] = e_y
    for s in range(b - 1, -1, -1):
        pre = (bound[s + 1] + e_u) / gain
        bound[s] = max(e_y, pre) if s >= a else pre
    return bound


def rtamt_box_formula(boxes: Mapping[str, tuple[Sequence[float], Sequence[float]]],
                      variables: tuple[str, str] = ("ya", "yb")) -> dict[str, str]:
    """rtamt text of each box ``name -> ((lo1, lo2), (hi1, hi2))`` as four comparisons."""
    a, b = variables
    return {name: f"(({a} >= {lo[0]}) and ({a} <= {hi[0]}) and ({b} >= {lo[1]}) and "
                  f"({b} <= {hi[1]}))" for name, (lo, hi) in boxes.items()}


def rtamt_robustness(spec_text: str, signals: Any, times: Any, *,
                     variables: tuple[str, str] = ("ya", "yb"),
                     sampling_period: float | None = None) -> np.ndarray:
    """Robustness of every 2-D signal from every sample by rtamt (the STL chapter's peer).

    Parameters
    ----------
    spec_text
        An rtamt discrete-time specification over the two ``variables``.
    signals
        ``(B, T, 2)`` (or ``(T, 2)``) signals.
    times
        ``(T,)`` sample times.
    sampling_period
        Declared to rtamt (in seconds) when the times are not ``0, 1, 2, …``.

    Returns
    -------
    numpy.ndarray
        ``(B, T)`` robustness values.
    """
    import rtamt

    y = np.asarray(signals, dtype=float)
    if y.ndim == 2:
        y = y[None]
    t = np.asarray(times, dtype=float)
    if y.ndim != 3 or y.shape[2] != 2 or y.shape[1] != t.size:
        raise ValueError(f"signals: expected shape (B, {t.size}, 2), got {np.shape(signals)}")
    spec = rtamt.StlDiscreteTimeSpecification()
    for v in variables:
        spec.declare_var(v, "float")
    if sampling_period is not None:
        spec.set_sampling_period(sampling_period, "s", 0.1)
    spec.spec = spec_text
    spec.parse()
    return np.array([[r for _, r in spec.evaluate({"time": list(t), variables[0]: list(s[:, 0]),
                                                  variables[1]: list(s[:, 1])})] for s in y])


def entering_leaving(enter: Mapping[str, Any], leave: Mapping[str, Any]) -> Table:
    """The distinct entering and leaving times of each target over all runs (Fig. 2's numbers).

    ``enter[name]``/``leave[name]`` are per-run times in seconds (``nan`` or ``inf`` = never).
    """
    rows = []
    for name in enter:
        e = np.asarray(enter[name], dtype=float)
        lv = np.asarray(leave.get(name, []), dtype=float)
        rows.append((name, _times_text(e), _times_text(lv)))
    return Table(("target", "entering (s)", "leaving (s)"), rows)


def _times_text(values: np.ndarray) -> str:
    finite = sorted({float(v) for v in values[np.isfinite(values)]})
    text = " or ".join(f"{v:g}" for v in finite) if finite else "never"
    if finite and not np.isfinite(values).all():
        text += " (some runs never)"
    return text


def open_loop_disturbance_spread(gain: Fraction | float, w_bar: Fraction | float,
                                 steps: int) -> Fraction | float:
    """Radius of the disturbance's reach after ``steps`` open-loop steps of ``x⁺ = gain·x + u + w``.

    Read literally, Definition 4.2 asks for one input sequence that works for every disturbance
    sequence: then ``x_k`` lies in a ball of radius ``w̄ · Σ_{j<k} gain^j`` around the nominal
    state, whatever the inputs are.
    """
    if steps < 0:
        raise ValueError(f"steps: expected >= 0, got {steps!r}")
    return w_bar * sum(gain**j for j in range(steps))


# --------------------------------------------------------------------------------------------
# the findings: every claim of the paper checked in the book
# --------------------------------------------------------------------------------------------


def _f(value: float, digits: int = 6) -> str:
    return f"{float(value):.{digits}f}"


def findings() -> Table:
    """Every claim of the paper the book checks: paper's value, ours, verdict, chapter.

    Computed from the public API when called (a few seconds: exact tubes, relation checks, the
    Section V closed loop with 100 realizations).
    """
    from hierstl.design import max_input_set, min_epsilon_for_interface
    from hierstl.examples import (
        example41_epsilon_sweep,
        example41_exact,
        example41_systems,
        section5,
        section5_systems,
    )
    from hierstl.examples.example41 import PAPER_ABSTRACT, PAPER_CONCRETE
    from hierstl.relation import (
        NormSimulationFunction,
        check_relation,
        check_simulation_function,
        literal_admissibility_witness,
    )

    ch3, ch4 = Link("relation", "03_relation.html"), Link("Example 4.1", "04_example41.html")
    ch5, ch6 = Link("Section V", "05_section5.html"), Link("computation", "06_computation.html")
    fi = Link("below", "#definition-4-2-two-readings")
    rows: list[tuple[Any, ...]] = []

    ex = example41_exact()
    end = len(ex.concrete.radii) - 1
    for label, paper, ours, step in (
            ("Ex. 4.1: S^Σ_φ is the ball of radius", PAPER_CONCRETE, ex.direct_radius,
             ex.paper_steps()[0]),
            ("Ex. 4.1: S^Σ′_φ^ε is the ball of radius", PAPER_ABSTRACT, ex.abstract_radius,
             ex.paper_steps()[1])):
        where = ("" if step is None else
                 f": the paper's value is our tube at s = {step}, {end - step} step(s) before "
                 f"the window's end")
        rows.append((label, f"{paper} ≈ {_f(paper)}", f"{ours} ≈ {_f(ours)}",
                     ("agrees" if ours == paper else "differs" + where), ch4))
    best = example41_epsilon_sweep([0.5], gain=None)[0]
    paper_hier = PAPER_ABSTRACT + ex.eps
    tie = best.hierarchical_radius == best.direct_radius
    rows.append(("Ex. 4.1: hierarchical set S^Σ′ ⊕ B_ε ⊋ direct set",
                 f"holds ({_f(paper_hier, 2)} > {_f(PAPER_CONCRETE, 2)})",
                 f"{_f(ex.hierarchical_radius)} vs {_f(ex.direct_radius)}; best gain "
                 f"K = {float(best.gain):g}: {_f(best.hierarchical_radius)} vs "
                 f"{_f(best.direct_radius)}",
                 "holds" if ex.hierarchical_larger else
                 "does not hold (smaller" + ("; a tie at best)" if tie else ")"), ch4))

    con, ab, itf = example41_systems()
    rel = check_relation(con, ab, itf, epsilon=0.5)
    adm = rel.part("admissibility")
    margin = 5.2 - adm.upper
    rows.append(("Ex. 4.1: U′ = B(3.95) is admissible (‖u‖ ≤ 5.2)", "yes",
                 f"worst ‖u‖ = {_f(adm.upper)} ({adm.bound_kind}); relation {rel.verdict.name}",
                 ("holds" + (", with zero margin" if abs(margin) < 1e-9 else
                             f", margin {margin:.6f}")) if margin > -1e-9 else "fails", ch3))
    lit = literal_admissibility_witness(con, ab, itf, epsilon=0.5)
    rows.append(("Def. 3.1, second bullet read literally (any past u ∈ U)", "(implied)",
                 f"u₁ = {np.round(lit.u, 6).tolist()} leaves U by {_f(lit.value)}",
                 ("fails (confirmed witness); the book certifies the first bullet" if
                  lit.confirmed else "no confirmed counterexample"), ch3))

    con5, ab5, itf5 = section5_systems()
    rel5 = check_relation(con5, ab5, itf5, epsilon=0.6)
    adm5, nxt5 = rel5.part("admissibility"), rel5.part("Def. 3.3 (ii)")
    worst_u = max(adm5.detail("worst-case |u_1|"), adm5.detail("worst-case |u_2|"))
    rows.append(("Sec. V: U′ = [−2.2, 2.2]² is admissible (|u_i| ≤ 3.5)", "yes",
                 f"worst |u_i| = {_f(worst_u)}", "holds" if worst_u <= 3.5 else "fails", ch3))
    largest = max_input_set(con5, ab5, itf5, 0.6, kind="box").value
    largest41 = max_input_set(con, ab, itf, 0.5, kind="ball").value
    rows.append(("largest admissible U′ for the paper's gain", "3.95 (Ex. 4.1), 2.2 (Sec. V)",
                 f"radius {_f(largest41)} (Ex. 4.1), half-width {_f(largest)} (Sec. V)",
                 ("the paper's choices are admissible" if largest41 >= 3.95 - 1e-9 and
                  largest >= 2.2 else "a choice of the paper is not admissible")
                 + ("; Sec. V's is not the largest" if largest > 2.2 + 1e-6 else ""), ch3))
    e41 = min_epsilon_for_interface(con, ab, itf)[0].value
    e5 = min_epsilon_for_interface(con5, ab5, itf5)[0].value
    rows.append(("smallest ε for the paper's gain", "0.5 (Ex. 4.1), 0.6 (Sec. V) chosen",
                 f"{_f(e41)} (Ex. 4.1), {_f(e5)} (Sec. V)",
                 "the paper's ε are feasible" if e41 <= 0.5 and e5 <= 0.6 else
                 "a paper ε is below the smallest", ch3))
    rows.append(("Sec. V: relation at ε = 0.6 (next error ≤ ε)", "holds",
                 f"sup next error ≤ {_f(nxt5.value)} ({nxt5.bound_kind}); attained "
                 f"{_f(nxt5.lower)}", "holds" if nxt5.value <= 0.6 else "fails", ch3))
    V = NormSimulationFunction.identity(2)
    as_written = check_simulation_function(con5, ab5, itf5, V, alpha_lower=1.0, alpha_upper=1.0,
                                           sigma=1.0, gamma=0.995)
    wit = as_written.part("(6)").witness
    rows.append(("Sec. V: V = ‖x − z‖ is a robust simulation function (ineq. (6))", "(implied)",
                 f"at x = z, w = 0: V⁺ − (1 − γ)V − σ(0) = {_f(wit.value)} > 0 (confirmed: "
                 f"{wit.confirmed})",
                 ("fails for every V: (5) forces V(x, x) = 0, the next error is 0.1·sin x ≠ 0"
                  if wit.confirmed and as_written.verdict.name == "FALSIFIED" else
                  as_written.verdict.name), ch3))
    spread = open_loop_disturbance_spread(Fraction(3), Fraction(1, 5), 5)
    rows.append(("Def. 4.2 read literally (one input sequence for all w)", "(not discussed)",
                 f"disturbance reach at k = 5: {float(spread):g} vs radius 10",
                 "direct set empty" if spread > 10 else "not decided here", fi))
    paper_row = lipschitz_counterexample(eps=0.5, lipschitz=2.0).rows[0]
    rows.append(("Thm. 4.1: ρ^φ^ε(q) ≥ 0 and ‖y − q‖ ≤ ε give y ⊨ φ", "for any g_μ",
                 f"g(y) = 2y₁, ε = 0.5: q₁ = {paper_row[1]} ⊨ μ^ε, y₁ = {paper_row[2]} gives "
                 f"g(y) = {paper_row[3]}",
                 "holds for 1-Lipschitz g_μ only" if paper_row[-1] == "y ⊭ μ" else "holds",
                 Link("below", "#theorem-4-1-needs-1-lipschitz-predicate-functions")))

    sc = section5()
    res = sc.run(n_runs=100, disturbances="uniform", seed=0)
    c = res.concrete
    times = entering_leaving(c.enter, c.leave)
    paper_times = {"S1": ("29.5 or 30", "36.5 or 37.5"), "S2": ("68 or 68.5", "—")}
    for name, entered, left in times.rows:
        pe, pl = paper_times.get(name, ("—", "—"))
        rows.append((f"Fig. 2: {name} entered / left at (s)", f"{pe} / {pl}",
                     f"{entered} / {left}", "similar (our layout and rule)", ch5))
    rows.append(("Sec. V: all 100 runs satisfy φ, ‖y − q‖ ≤ 0.6, u ∈ U", "yes",
                 f"{res.all_satisfied}, max ‖y − q‖ = {c.max_error.max():.3f}, "
                 f"{res.inputs_admissible}", "holds" if res.all_satisfied and
                 res.precision_kept and res.inputs_admissible else "FAILS", ch5))
    rows.append(("timings: construction 2.4692 s, 0.322 s per online step", "Matlab, i7-6600U",
                 "measured at build time (table below, not checked)", "not comparable 1:1",
                 ch6))
    return Table(("claim", "paper", "computed here", "verdict", "chapter"), rows)


# --------------------------------------------------------------------------------------------
# Definition 4.2, Theorem 4.1 and the Section V timings
# --------------------------------------------------------------------------------------------


def definition42_readings() -> Table:
    """Example 4.1's direct and hierarchical initial sets under both readings of Definition 4.2.

    *Open loop* (∃ an input sequence, ∀ disturbance sequences): after ``k`` steps of
    ``x⁺ = 3x + u + w`` the disturbance alone spreads ``x_k`` over a ball of radius
    ``w̄·Σ_{j<k} 3^j`` around the nominal state, whatever the inputs; at ``k = 5`` that radius
    (24.2) exceeds the radius 10 of the predicate's ball, so no input sequence keeps ``x_5`` in
    it and the direct set is empty. *Feedback* (∃ a causal policy): the exact ball recursion of
    :func:`hierstl.examples.example41_exact`.
    """
    from hierstl.examples import example41_epsilon_sweep, example41_exact

    ex = example41_exact()
    spread = open_loop_disturbance_spread(Fraction(3), Fraction(1, 5), 5)
    best = example41_epsilon_sweep([0.5], gain=None)[0]
    open_direct = "empty" if spread > 10 else "not empty"
    rows = [
        ("open loop: ∃ u₀u₁…, ∀ w", f"{open_direct} (spread at k = 5: {float(spread):g} > 10)",
         f"ball of radius {_f(ex.hierarchical_radius)}",
         "holds trivially (a set contains the empty set)"),
        ("feedback: ∃ policy u_k = π_k(x₀…x_k), ∀ w", f"ball of radius {_f(ex.direct_radius)}",
         f"{_f(ex.hierarchical_radius)} (paper's gain), {_f(best.hierarchical_radius)} (best "
         f"gain K = {float(best.gain):g})",
         "never strict: the hierarchical controller is itself such a policy"),
    ]
    return Table(("reading of Def. 4.2", "direct S^Σ_φ", "hierarchical S^Σ′_φ^ε ⊕ B_ε",
                  "hierarchical ⊇ direct"), rows)


def lipschitz_counterexample(eps: float = 0.5, lipschitz: float = 2.0) -> Table:
    """Theorem 4.1 with a predicate that is not 1-Lipschitz: ``g(y) = L·y₁ ≥ 0``.

    The paper's tightening ``g(q) ≥ ε`` lets ``q₁ = ε/L``; an output ``y₁ = q₁ − ε`` within ε of
    ``q`` then has ``g(y) = ε − Lε < 0`` for ``L > 1``. Tightening by ``Lε`` (what
    :meth:`hierstl.stl.Formula.tighten` does) restores the theorem.
    """
    if eps <= 0 or lipschitz <= 0:
        raise ValueError(f"eps, lipschitz: expected > 0, got {eps!r}, {lipschitz!r}")
    rows = []
    for name, margin in (("paper: g(q) ≥ ε", eps), ("hierstl: g(q) ≥ Lε", lipschitz * eps)):
        q1 = margin / lipschitz
        y1 = q1 - eps
        rows.append((name, f"{q1:g}", f"{y1:g}", f"{lipschitz * y1:g}",
                     "y ⊨ μ" if lipschitz * y1 >= 0 else "y ⊭ μ"))
    return Table(("tightening", "q₁ (on the boundary)", "y₁ = q₁ − ε", "g(y)", "verdict"),
                 rows, title=f"g(y) = {lipschitz:g}·y₁ ≥ 0, ε = {eps:g}")


@dataclass(frozen=True)
class Section5Timings:
    """Wall-clock medians of the Section V computations, in seconds (see :func:`section5_timings`).

    ``online_step`` is one step of Algorithm 2 on the abstract system only (lines 1–3: the
    feasible set, the choice of ``v_k``, ``z_{k+1}``); ``closed_loop`` is a whole
    :meth:`~hierstl.examples.scenario.Scenario.run` (the abstract run, ``n_runs`` concrete
    realizations, their robustness and event times), so ``closed_loop / n_steps`` is *not* the
    online step.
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
    """Lines 1–3 of Algorithm 2 along the abstract trajectory only; returns the last ``z``."""
    syn = controller.synthesizer
    z = np.asarray(scenario.z0, float)
    progress = syn.initial_progress(z)
    for k in range(scenario.n_steps if n_steps is None else n_steps):
        v, progress, _ = syn.step(z, k, progress)
        z = scenario.abstract.g(z, v)
    return z


def section5_timings(scenario: Any = None, *, repeat: int = 5, n_runs: int = 100
                     ) -> Section5Timings:
    """Time Algorithm 1, one online step and the closed loop of Section V (medians)."""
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


# --------------------------------------------------------------------------------------------
# interface design: the relation chapter's table and trade-off curve
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class InputSetTradeoff:
    """Largest admissible ``U′`` size against ε, for the designed gain and a fixed one.

    ``fixed`` is ``nan`` where the fixed gain's relation fails (ε below its smallest invariant ε)
    or no ``U′`` is admissible.
    """

    eps: np.ndarray
    designed: np.ndarray
    fixed: np.ndarray
    fixed_min_eps: float
    size_name: str


def input_set_tradeoff(concrete: Any, abstract: Any, interface: Any, eps_grid: Sequence[float],
                       *, kind: str) -> InputSetTradeoff:
    """Solve the interface design at every ε of ``eps_grid`` (one compiled SDP, re-solved) and
    the exact largest ``U′`` of the given interface's gain (:func:`hierstl.design.max_input_set`).

    Parameters
    ----------
    concrete, abstract, interface
        The systems and the (fixed-gain) interface.
    eps_grid
        Precisions ε > 0.
    kind
        ``"ball"`` or ``"box"`` (shape of ``U′``).
    """
    from hierstl.design import DesignProblem, max_input_set, min_epsilon_for_interface

    grid = np.asarray(eps_grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or (grid <= 0).any():
        raise ValueError(f"eps_grid: expected precisions > 0, got {eps_grid!r}")
    problem = DesignProblem(concrete, abstract, kind=kind)
    designed = np.array([problem.solve(e).size for e in grid])
    e_min = min_epsilon_for_interface(concrete, abstract, interface)[0].value
    fixed = np.array([max_input_set(concrete, abstract, interface, e, kind=kind).value
                      if e >= e_min else np.nan for e in grid], dtype=float)
    fixed[fixed < 0] = np.nan
    return InputSetTradeoff(grid, designed, fixed, float(e_min),
                            "radius" if kind == "ball" else "half-width")


def design_table(cases: Mapping[str, tuple[Any, Any, Any, float, str]]) -> Table:
    """For each ``name -> (concrete, abstract, interface, ε, kind)``: the paper's gain (smallest ε,
    largest ``U′`` at ε) beside the designed gain (largest ``U′`` at ε, certified by
    :func:`hierstl.relation.check_relation`; smallest ε over all gains)."""
    from hierstl.design import (
        design_interface,
        design_min_epsilon,
        max_input_set,
        min_epsilon_for_interface,
    )
    from hierstl.relation import check_relation
    from hierstl.systems import AbstractSystem

    rows = []
    for name, (c, a, i, eps, kind) in cases.items():
        e_exact = min_epsilon_for_interface(c, a, i)[0].value
        s_paper = max_input_set(c, a, i, eps, kind=kind).value
        des = design_interface(c, a, eps, kind=kind)
        certified = check_relation(c, AbstractSystem.from_affine(a.affine, des.U_prime),
                                   des.interface, eps)
        dmin = design_min_epsilon(c, a, kind=kind)
        rows.append((name, f"{eps:g}", f"{e_exact:.6f}", f"{s_paper:.6f}", f"{des.size:.4f}",
                     certified.verdict.name, f"{dmin.epsilon:.4f}"))
    return Table(("", "ε", "paper's K: smallest ε", "paper's K: largest U′ at ε",
                  "designed K: largest U′ (SDP, 4 dec.)", "designed: relation",
                  "smallest ε over all K"), rows)


def relation_monte_carlo(concrete: Any, abstract: Any, interface: Any, eps: float, *,
                         v_bar: float, n_runs: int = 100, n_steps: int = 60, seed: int = 0
                         ) -> Any:
    """Closed loops of the interface with inputs and disturbances at extreme points (not a proof).

    Abstract inputs are random vertices of the box ``[−v̄, v̄]²``, initial abstract states
    uniform in ``[−1, 1]²`` and initial errors on the boundary of the ε-set; disturbances are
    random vertices of ``W``. Returns the closed loop of
    :func:`hierstl.interface.simulate_closed_loop`.
    """
    from hierstl.interface import simulate_closed_loop

    rng = np.random.default_rng(seed)
    v = rng.choice([-v_bar, v_bar], size=(n_runs, n_steps, 2))
    z0 = rng.uniform(-1, 1, (n_runs, 2))
    d = rng.standard_normal((n_runs, 2))
    x0 = z0 + eps * d / np.linalg.norm(d, axis=1, keepdims=True)
    return simulate_closed_loop(concrete, abstract, interface, x0, z0, v,
                                disturbances="extreme", seed=seed)


# --------------------------------------------------------------------------------------------
# Example 4.1: the general construction against the closed form, the ε sweep
# --------------------------------------------------------------------------------------------


def inscribed_tube_check(tree: Any, exact_radii: Sequence[Any], radius: float,
                         input_radius: float, *, vertices: int = 64, tol: float = 1e-9
                         ) -> tuple[Table, bool]:
    """Compare the polygon tube of a tree of ``G_[5,10](‖y‖ ≤ radius)`` with the exact balls.

    Every polygon must lie inside the exact ball (soundness: circumscribed radius ≤ ``r_s``) and
    contain the ball shrunk by the propagated bound of :func:`inscribed_polygon_bounds`
    (inscribed radius ≥ ``r_s − e_s``).

    Returns
    -------
    (Table, bool)
        One row per step ``s`` and whether every step is within the bound.
    """
    exact = [float(r) for r in exact_radii]
    bound = inscribed_polygon_bounds(radius, input_radius, vertices=vertices,
                                     window=(5, len(exact) - 1))
    rows, ok = [], True
    for s, r in enumerate(exact):
        piece = tree.root.at(s).pieces[0]
        r_in = float(np.min(piece.b))
        r_out = float(np.max(np.linalg.norm(piece.vertices(), axis=1)))
        ok &= (r_out <= r + tol) and (r_in >= r - bound[s] - tol)
        rows.append((s, f"{r:.6f}", f"{r_in:.6f}", f"{r_out:.6f}", f"{bound[s]:.2e}"))
    return Table(("s", "exact r_s", "inscribed", "circumscribed", "bound e_s"), rows), bool(ok)


def sweep_table(rows: Iterable[Any]) -> Table:
    """The rows of :func:`hierstl.examples.example41_epsilon_sweep` as a table."""
    out = []
    for r in rows:
        hier = "—" if r.hierarchical_radius is None else f"{float(r.hierarchical_radius):.6f}"
        out.append((f"{float(r.eps):.3f}", f"{float(r.gain):.4f}", f"{float(r.v_bar):.4f}",
                    str(r.relation_holds), str(r.theorem31_holds), hier,
                    f"{float(r.direct_radius):.6f}", str(r.hierarchical_larger)))
    return Table(("ε", "K", "U′ radius", "Def. 3.3", "Thm. 3.1", "r′₀ + ε", "direct r₀",
                  "hierarchical larger?"), out)


# --------------------------------------------------------------------------------------------
# the computation chapter: growth with the window length
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ConstructionGrowth:
    """Algorithm 1 on ``F_[0,b] S1`` alone and with ``G_[0,∞)(X ∧ ¬O)``, for growing ``b``.

    ``*_facets`` count the facets of the root set at ``k = 0`` (summed over its convex pieces):
    the cost of a backward step follows them.
    """

    windows: tuple[float, ...]
    reach_seconds: tuple[float, ...]
    reach_safe_seconds: tuple[float, ...]
    reach_facets: tuple[int, ...]
    reach_safe_facets: tuple[int, ...]

    def table(self) -> Table:
        """One row per window end ``b``."""
        rows = [(f"{b:g}", f"{1e3 * t1:.2f}", f"{f1}", f"{1e3 * t2:.2f}", f"{f2}")
                for b, t1, f1, t2, f2 in zip(self.windows, self.reach_seconds, self.reach_facets,
                                             self.reach_safe_seconds, self.reach_safe_facets,
                                             strict=True)]
        return Table(("b (s)", "F alone (ms)", "facets at k = 0", "with G(X ∧ ¬O) (ms)",
                      "facets at k = 0"), rows, title="Algorithm 1 against the window length")


def _root_facets(tree: Any) -> int:
    return int(sum(len(piece.b) for piece in tree.root.at(0).pieces))


def construction_growth(scenario: Any, windows: Sequence[float], *, repeat: int = 5
                        ) -> ConstructionGrowth:
    """Time Algorithm 1 (:func:`hierstl.hierarchy.initialize`) on ``F_[0,b] S1`` with and without
    the safety conjunct, and count the facets of each root set."""
    from hierstl.hierarchy import initialize
    from hierstl.stl import parse

    out: dict[str, list[Any]] = {"t1": [], "t2": [], "f1": [], "f2": []}
    for b in windows:
        for key, text in (("1", f"F[0,{b:g}] S1"), ("2", f"G[0,inf)(X & !O) & F[0,{b:g}] S1")):
            formula = parse(text, predicates=scenario.regions)
            out["t" + key].append(median_seconds(
                lambda f=formula: initialize(scenario.abstract, f, scenario.eps), repeat=repeat))
            out["f" + key].append(_root_facets(initialize(scenario.abstract, formula,
                                                          scenario.eps)))
    return ConstructionGrowth(tuple(float(b) for b in windows), tuple(out["t1"]),
                              tuple(out["t2"]), tuple(out["f1"]), tuple(out["f2"]))


# --------------------------------------------------------------------------------------------
# small helpers of the STL and beyond-the-paper chapters
# --------------------------------------------------------------------------------------------


def perturbations_within(q: Any, eps: float, *, n: int = 2000, seed: int = 0) -> np.ndarray:
    """``n`` signals within ε of ``q`` at every sample; at each sample half of them (on
    average) lie exactly at distance ε, the others uniformly inside the ball.

    Parameters
    ----------
    q
        ``(T, d)`` signal.
    eps
        Radius ε > 0.

    Returns
    -------
    numpy.ndarray
        ``(n, T, d)``.
    """
    base = np.asarray(q, dtype=float)
    if base.ndim != 2:
        raise ValueError(f"q: expected shape (T, d), got {base.shape}")
    if not eps > 0:
        raise ValueError(f"eps: expected > 0, got {eps!r}")
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(n, *base.shape))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    on_sphere = rng.random((n, base.shape[0])) < 0.5
    radius = np.where(on_sphere, 1.0, rng.random((n, base.shape[0])) ** (1 / base.shape[1]))
    return base + eps * radius[..., None] * direction


def runs_from_starts(scenario: Any, tree: Any, formula: Any, starts: Sequence[Any], *,
                     n_runs: int = 100, seed: int = 0) -> dict[tuple[float, ...], Any]:
    """Algorithm 2 in closed loop from several abstract starts ``z₀`` (the tree's own formula).

    The controller is the scenario's (interface, rule, gain, step) on ``tree``; each start gets
    :func:`hierstl.hierarchy.closed_loop` with ``n_runs`` realizations.
    """
    from hierstl.hierarchy import HierarchicalController, closed_loop

    ctrl = HierarchicalController(tree, concrete=scenario.concrete, abstract=scenario.abstract,
                                  interface=scenario.interface, rule=scenario.rule,
                                  gain=scenario.gain, max_step=scenario.max_step)
    return {tuple(float(c) for c in z0): closed_loop(
        ctrl, np.asarray(z0, dtype=float), scenario.n_steps, n_runs=n_runs, seed=seed,
        eps=scenario.eps, formula=formula, regions=scenario.target_regions) for z0 in starts}


def closed_loop_table(results: Mapping[str, Any], *, eps: float | None = None) -> Table:
    """One row per closed loop (``label -> result`` of ``Scenario.run`` / ``closed_loop``).

    Columns: whether every run satisfies φ, the smallest robustness ``ρ^φ(y)``, the largest
    ``‖y_k − q_k‖`` (against ``eps`` if given) and whether ``u_k ∈ U`` throughout.
    """
    rows = []
    for label, r in results.items():
        c = r.concrete
        err = f"{c.max_error.max():.4f}" + (f" ≤ {eps:g}: {r.precision_kept}" if eps else "")
        rows.append((str(label), f"{c.n_runs}", str(r.all_satisfied), f"{c.rho.min():.3f}", err,
                     str(r.inputs_admissible)))
    return Table(("closed loop", "runs", "all satisfy φ", "min ρ^φ(y)", "max ‖y − q‖",
                  "u ∈ U"), rows)
