"""Recomputations the chapters show: the STL chapter's rtamt cross-check, the bound recursion of
Example 4.1, entering/leaving times, the Section V timings, interface-design tables, the
construction's growth and small helpers of the later chapters."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import partial
from typing import Any

import numpy as np

from .environment import median_seconds
from .table import Table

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

    Parameters
    ----------
    radius : float
        Radius of the predicate's ball ``‖y‖ ≤ radius`` (> 0).
    input_radius : float
        Radius of the input ball (> 0).
    gain : float, default 3.0
        The scalar gain of ``x⁺ = gain·x + u`` (> 0).
    window : tuple of int, default (5, 10)
        The window ``(a, b)`` of the G in steps, ``0 ≤ a ≤ b``.
    vertices : int, default 64
        Number of vertices of the inscribed polygons.

    Returns
    -------
    numpy.ndarray
        ``e_s`` for ``s = 0 … b``: every polygon of the tube must contain the exact ball shrunk by
        ``e_s``.

    Raises
    ------
    ValueError
        If the window is not ``0 ≤ a ≤ b`` or ``gain``, ``radius`` or ``input_radius`` is not
        positive.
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
    """rtamt text of each box ``name -> ((lo1, lo2), (hi1, hi2))`` as four comparisons.

    Parameters
    ----------
    boxes : Mapping of str to (lo, hi)
        Lower and upper corners of each box by name.
    variables : tuple of str, default ("ya", "yb")
        The rtamt names of the two signal components.

    Returns
    -------
    dict of str to str
        The rtamt formula text of each box.
    """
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
    variables
        The rtamt names of the two signal components.
    sampling_period
        Declared to rtamt (in seconds) when the times are not ``0, 1, 2, …``.

    Returns
    -------
    numpy.ndarray
        ``(B, T)`` robustness values.

    Raises
    ------
    ValueError
        If ``signals`` is not of shape ``(B, T, 2)`` or ``(T, 2)`` with ``T`` matching ``times``.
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

    Parameters
    ----------
    enter : Mapping of str to array_like
        Per-run entering times in seconds of each target (``nan`` or ``inf``: never).
    leave : Mapping of str to array_like
        Per-run leaving times in seconds of each target (same convention; a missing target has
        none).

    Returns
    -------
    Table
        One row per target of ``enter``.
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

    Parameters
    ----------
    gain : Fraction or float
        The scalar gain of the dynamics.
    w_bar : Fraction or float
        The disturbance bound w̄ (``|w| ≤ w̄``).
    steps : int
        Number of open-loop steps k (≥ 0).

    Returns
    -------
    Fraction or float
        ``w̄ · Σ_{j<k} gain^j`` (exact for :class:`~fractions.Fraction` arguments).

    Raises
    ------
    ValueError
        If ``steps`` is negative.
    """
    if steps < 0:
        raise ValueError(f"steps: expected >= 0, got {steps!r}")
    return w_bar * sum(gain**j for j in range(steps))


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

    Parameters
    ----------
    tree : TTLT
        The tree whose root tube holds one polygon per step.
    exact_radii : sequence of float
        The exact radii ``r_s`` for ``s = 0 … b`` (``b ≥ 5``).
    radius : float
        Radius of the predicate's ball.
    input_radius : float
        Radius of the input ball.
    vertices : int, default 64
        Number of vertices of the inscribed polygons.
    tol : float, default 1e-9
        Tolerance of both comparisons.

    Returns
    -------
    (Table, bool)
        One row per step ``s`` and whether every step is within the bound.

    Raises
    ------
    ValueError
        If fewer than six radii are given or ``radius``/``input_radius`` is not positive (see
        :func:`inscribed_polygon_bounds`).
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
    """The rows of :func:`hierstl.examples.example41_epsilon_sweep` as a table.

    Parameters
    ----------
    rows : iterable
        The sweep's rows (one per ε).

    Returns
    -------
    Table
    """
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

    Attributes
    ----------
    windows : tuple of float
        The window ends ``b`` in seconds.
    reach_seconds : tuple of float
        Median seconds of Algorithm 1 on ``F_[0,b] S1`` alone.
    reach_safe_seconds : tuple of float
        Median seconds with the safety conjunct ``G_[0,∞)(X ∧ ¬O)``.
    reach_facets : tuple of int
        Facets of the root set at ``k = 0`` of ``F_[0,b] S1`` alone.
    reach_safe_facets : tuple of int
        Facets of the root set at ``k = 0`` with the safety conjunct.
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
    the safety conjunct, and count the facets of each root set.

    Parameters
    ----------
    scenario : Scenario
        Supplies the abstract system, ε and the regions ``S1``, ``X`` and ``O``.
    windows : sequence of float
        The window ends ``b`` in seconds.
    repeat : int, default 5
        Timed repeats of each construction (the median is taken).

    Returns
    -------
    ConstructionGrowth

    Raises
    ------
    ValueError
        If ``repeat`` is not a positive integer.
    """
    from hierstl.hierarchy import initialize
    from hierstl.stl import parse

    out: dict[str, list[Any]] = {"t1": [], "t2": [], "f1": [], "f2": []}
    for b in windows:
        for key, text in (("1", f"F[0,{b:g}] S1"), ("2", f"G[0,inf)(X & !O) & F[0,{b:g}] S1")):
            formula = parse(text, predicates=scenario.regions)
            out["t" + key].append(median_seconds(
                partial(initialize, scenario.abstract, formula, scenario.eps), repeat=repeat))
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
    n
        Number of signals.
    seed
        Seed of the random directions and radii.

    Returns
    -------
    numpy.ndarray
        ``(n, T, d)``.

    Raises
    ------
    ValueError
        If ``q`` is not two-dimensional or ``eps`` is not positive.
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

    Parameters
    ----------
    scenario : Scenario
        Supplies the systems, interface, rule, gain, step bound, horizon, ε and target regions.
    tree : TTLT
        The tree the controller follows.
    formula : Formula
        The formula each run's robustness is computed for.
    starts : sequence of array_like
        The abstract initial states ``z₀``.
    n_runs : int, default 100
        Concrete realizations per start.
    seed : int, default 0
        Seed of the concrete realizations (passed to :func:`~hierstl.hierarchy.closed_loop`).

    Returns
    -------
    dict
        The closed-loop result of each start, keyed by the start as a tuple of floats.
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

    Columns: whether every run satisfies φ, the smallest robustness ``ρ(y; φ)``, the largest
    ``‖y_k − q_k‖`` (against ``eps`` if given) and whether ``u_k ∈ U`` throughout.

    Parameters
    ----------
    results : Mapping of str to object
        Closed-loop result by label.
    eps : float, optional
        The precision ε the largest error is compared with.

    Returns
    -------
    Table
        One row per closed loop.
    """
    rows = []
    for label, r in results.items():
        c = r.concrete
        err = f"{c.max_error.max():.4f}" + (f" ≤ {eps:g}: {r.precision_kept}" if eps else "")
        rows.append((str(label), f"{c.n_runs}", str(r.all_satisfied), f"{c.rho.min():.3f}", err,
                     str(r.inputs_admissible)))
    return Table(("closed loop", "runs", "all satisfy φ", "min ρ(y; φ)", "max ‖y − q‖",
                  "u ∈ U"), rows)


def construction_support(abstract: Any, eps: float, formulas: Sequence[str],
                         predicates: Mapping[str, Any]) -> Table:
    """Which formulas the tTLT construction builds and which it refuses, in its own words.

    Each formula is parsed and handed to :func:`hierstl.hierarchy.initialize`; the row shows
    the tree's guarantee (EXACT, INNER …) or the construction's refusal message, so a chapter
    states what the construction supports by running it, not by describing it.

    Parameters
    ----------
    abstract : AbstractSystem
        The system the trees are built on.
    eps : float
        The precision ε the formulas are tightened by.
    formulas : sequence of str
        Formula texts (parsed with ``predicates``).
    predicates : Mapping of str to Polytope
        The named regions the formulas use.

    Returns
    -------
    Table
        Columns formula, built, what the construction says.
    """
    from hierstl.errors import HierstlError
    from hierstl.hierarchy import initialize
    from hierstl.stl import parse

    rows = []
    for text in formulas:
        try:
            tree = initialize(abstract, parse(text, predicates=predicates), eps)
        except HierstlError as exc:
            rows.append((text, "refused", f"{type(exc).__name__}: {exc}"))
        else:
            rows.append((text, "built", f"{tree.approximation.name}: {tree.guarantee}"))
    return Table(("formula", "built", "what the construction says"), rows)
