"""The side-by-side table of ``benchmarks/results/stlpy_table.json`` as display tables, and the
counts behind the chapter's verdict; see :mod:`hierstl.interop.stlpy`."""

from __future__ import annotations

import math
from typing import Any, TypeGuard

__all__ = ["COLUMN_TITLES", "table_frames", "table_summary"]

#: Display titles of the table's backends, in the table's order.
COLUMN_TITLES = {
    "hierarchy": "HierarchicalSolver (abstraction chosen)",
    "ttlt": "hierarchy (tTLT)", "milp": "hierarchy (MILP)", "micp": "full MICP open loop",
    "micp_mpc": "full MICP re-planned", "gradient_stlpy": "gradient (stlpy's setting)",
    "gradient": "gradient, |u| ≤ 0.5", "direct": "direct robust tTLT",
}

_SHORT = {"infeasible": "infeasible", "timeout": "timeout", "not supported": "not supported",
          "no design": "no design", "solver failed": "failed", "not applicable": "n/a",
          "infeasible step": "infeasible step"}


def _finite(v: Any) -> TypeGuard[float]:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _rate(row: dict | None) -> str:
    if row is None:
        return "— (not run)"
    if not row.get("n_runs"):
        return f"— ({_SHORT.get(row.get('status', ''), row.get('status', ''))})"
    if row["backend"] == "gradient_stlpy":
        return f"{row['robustness_rate']:.2f}†"
    txt = f"{row['success_rate']:.2f}"
    if row["status"] == "timeout":  # MPC past its cap: the runs that finished
        txt += f" ({row['n_runs']} run{'' if row['n_runs'] == 1 else 's'}‡)"
    return txt


def _num(row: dict | None, key: str, fmt: str) -> str:
    if row is None or not row.get("n_runs") or not _finite(row.get(key)):
        return "—"
    text = format(row[key], fmt)
    # a negative value that rounds to zero keeps its sign visibly: -8.9e-16, not "-0.000"
    return f"{row[key]:.1e}" if row[key] < 0 and float(text) == 0 else text


def _seconds(row: dict | None) -> str:
    if row is None or row.get("status") == "not applicable":
        return "—"
    plan = row.get("construct_seconds")
    plan_txt = format(plan, ".3g") if _finite(plan) and plan > 0 else "—"
    step = row.get("seconds_per_step")
    step_txt = f"{1e3 * step:.3g}" if _finite(step) and row.get("n_runs") else "—"
    return "—" if plan_txt == step_txt == "—" else f"{plan_txt} / {step_txt}"


def table_frames(doc: dict) -> dict[str, Any]:
    """Three display tables (pandas DataFrames) of a table document: ``"success"`` (success
    rate by stlpy's robustness with u ∈ U; the status where nothing ran), ``"worst"`` (worst
    stlpy robustness over the runs) and ``"seconds"`` (construction or plan seconds / online
    milliseconds per step). Rows: scenario, T, w̄; columns: :data:`COLUMN_TITLES`. Missing values
    are "—" (the reason in brackets where there is one).

    Parameters
    ----------
    doc : dict
        The JSON document written by ``benchmarks/bench_stlpy.py --table``.

    Returns
    -------
    dict of str to pandas.DataFrame
    """
    import pandas as pd

    columns = [c for c in COLUMN_TITLES if c in doc.get("columns", COLUMN_TITLES)]
    cells = {(r["scenario"], r["T"], r["w_bar"], r["backend"]): r for r in doc["rows"]}
    keys = sorted({k[:3] for k in cells}, key=lambda k: (list(dict.fromkeys(
        r["scenario"] for r in doc["rows"])).index(k[0]), k[1], k[2]))
    index = pd.MultiIndex.from_tuples(keys, names=["scenario", "T", "w̄"])
    out = {}
    for name, fn in (("success", _rate), ("worst", lambda r: _num(r, "worst_robustness", ".3f")),
                     ("seconds", _seconds)):
        data = [[fn(cells.get((*k, c))) for c in columns] for k in keys]
        out[name] = pd.DataFrame(data, index=index, columns=[COLUMN_TITLES[c] for c in columns])
    return out


def table_summary(doc: dict, w_bar: float = 0.01) -> dict[str, Any]:
    """Counts over the (scenario, T) cells at ``w_bar``: for each backend how many cells it
    solves (every run satisfies stlpy's spec with u ∈ U), how many cells there are, and the
    median online seconds per step where it ran.

    Parameters
    ----------
    doc : dict
        The table document.
    w_bar : float
        The disturbance level counted.

    Returns
    -------
    dict
        ``cells`` (int), ``solved`` (backend → int), ``solved_where`` (backend → list of
        "scenario T=…"), ``median_step_seconds`` (backend → float or NaN).
    """
    import statistics

    rows = [r for r in doc["rows"] if r["w_bar"] == w_bar]
    cells = sorted({(r["scenario"], r["T"]) for r in rows})
    solved: dict[str, list[str]] = {}
    steps: dict[str, list[float]] = {}
    for r in rows:
        ok = bool(r.get("success")) and r.get("status") == "ok"
        solved.setdefault(r["backend"], [])
        if ok:
            solved[r["backend"]].append(f"{r['scenario']} T={r['T']}")
        if r.get("n_runs") and _finite(r.get("seconds_per_step")):
            steps.setdefault(r["backend"], []).append(r["seconds_per_step"])
    return {"cells": len(cells), "solved": {b: len(v) for b, v in solved.items()},
            "solved_where": solved,
            "median_step_seconds": {b: statistics.median(v) if v else math.nan
                                    for b, v in steps.items()}}
