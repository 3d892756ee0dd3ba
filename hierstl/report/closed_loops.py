"""Closed loops run and tabulated: runs from several starts, one row per closed loop, the entering
and leaving times of Fig. 2, and the rows of Example 4.1's ε sweep."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .book_table import Table

__all__ = ["closed_loop_table", "entering_leaving", "runs_from_starts", "sweep_table"]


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
