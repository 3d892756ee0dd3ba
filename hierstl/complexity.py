"""Complexity study: the direct approach on Σ against the hierarchical approach on Σ′.

The paper claims (Section I and IV) that the hierarchical approach "reduces the computational
complexity of the control synthesis" and is "in some cases applicable to a larger set of
initial states". This module measures both claims on a family where the concrete dimension
grows: the d-axis double integrator (n_x = 2d, :func:`hierstl.examples.double_integrator.
double_integrator`) abstracted by the d-axis single integrator (n_z = d), d = 1, 2, 3, with the
interface of :func:`~hierstl.examples.double_integrator.design_tracking_interface` and its
certified ε.

Approaches (each run in a fresh forked process with a wall-clock cap; a run over the cap is
killed and reported as "did not finish within X s"):

* ``"direct"`` — the robust tTLT of φ on Σ (:func:`hierstl.ttlt.construct_concrete`);
* ``"hierarchical"`` — the tTLT of φ^ε on Σ′ (:func:`hierstl.ttlt.construct_abstract`);
* ``"milp"`` — the MILP of φ^ε on Σ′ from the one initial state z₀ (:mod:`hierstl.milp`;
  this answers a smaller question — one plan from one state, not a satisfiable set).

Measured: wall time (without tracemalloc), peak traced Python memory (a second run under
``tracemalloc``; numpy buffers are traced, qhull/HiGHS internals are not), and for the trees
the number of distinct stored sets, convex pieces and facets (rows of the pieces'
H-representations). Initial sets: for the trees, the positions from rest from which the
approach guarantees φ — direct: {p : (p, 0) ∈ S^Σ_φ}; hierarchical: S^{Σ′}_{φ^ε} (x₀ = (z₀, 0),
e₀ = 0) — with their d-dimensional volumes (comparable: same space, same task).

The task in d dimensions (ours; boxes, τ = 0.5 s), over outputs y = p::

    X = [0, 10]^d, S1 = [6, 8] × [1, 3]^{d−1}, S2 = [1, 3]^d, z₀ = (2, …, 2)
    "full":  G[0,∞) X ∧ F[0,5] G[0,1] S1 ∧ F[7,12] S2
    "small": G[0,∞) X ∧ F[0,6] S1
"""

from __future__ import annotations

import importlib
import math
import time
import tracemalloc
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from hierstl.isolation import run_in_child
from hierstl.ttlt.tree import is_whole_space

__all__ = [
    "StudyRow",
    "TASKS",
    "TreeSize",
    "complexity_study",
    "run_approach",
    "study_task",
    "tree_size",
]

#: The task family (module docstring).
TASKS = {
    "full": "G[0,inf) X & F[0,5] G[0,1] S1 & F[7,12] S2",
    "small": "G[0,inf) X & F[0,6] S1",
}
APPROACHES = ("direct", "hierarchical", "milp")


def study_task(dims: int, size: str = "full") -> tuple[Any, dict[str, Any], np.ndarray]:
    """(φ, regions, z₀) of the study in ``dims`` output dimensions (module docstring).

    Parameters
    ----------
    dims : int
        Output dimension ``d ≥ 1``.
    size : str
        Task size of :data:`TASKS`.

    Returns
    -------
    formula : Formula
        φ.
    regions : dict
        Name → Polytope.
    z0 : numpy.ndarray
        The initial state.
    """
    from hierstl.sets import Polytope
    from hierstl.stl import parse

    if size not in TASKS:
        raise ValueError(f"study_task: size must be one of {sorted(TASKS)}, got {size!r}")
    d = int(dims)
    if not 1 <= d <= 6:
        raise ValueError(f"study_task: dims must be in 1…6, got {dims!r}")

    def box(first: tuple[float, float], rest: tuple[float, float]) -> Polytope:
        return Polytope.box([first[0]] + [rest[0]] * (d - 1), [first[1]] + [rest[1]] * (d - 1))

    regions = {"X": box((0, 10), (0, 10)), "S1": box((6, 8), (1, 3)), "S2": box((1, 3), (1, 3))}
    return parse(TASKS[size], predicates=regions), regions, np.full(d, 2.0)


@dataclass(frozen=True)
class TreeSize:
    """Size of a tTLT: distinct stored sets, convex pieces, facets (H-rep rows).

    Parameters
    ----------
    n_sets : int
        Distinct stored sets.
    n_pieces : int
        Convex pieces.
    n_facets : int
        Rows of their H-representations.
    """

    n_sets: int
    n_pieces: int
    n_facets: int


def tree_size(tree: Any) -> TreeSize:
    """Count the distinct sets stored in a tree's tubes (shared sets counted once).

    Parameters
    ----------
    tree : TTLT
        The tree.

    Returns
    -------
    TreeSize
    """
    seen: dict[int, Any] = {}
    for tube in tree.tubes():
        seqs = [tube.sets] + [seq for _, seq in tube.by_activation]
        for seq in seqs:
            for s in seq:
                if is_whole_space(s):  # no constraint: no pieces, no facets
                    continue
                seen.setdefault(id(s), s)
    pieces = facets = 0
    for s in seen.values():
        ps = getattr(s, "pieces", None)
        ps = (s,) if ps is None else ps
        pieces += len(ps)
        facets += sum(int(np.asarray(p.A).shape[0]) for p in ps)
    return TreeSize(len(seen), pieces, facets)


@dataclass(frozen=True)
class StudyRow:
    """One (dimension, approach) measurement; ``finished=False`` means killed at the cap.

    Parameters
    ----------
    dims, n_x, n_z : int
        Output, concrete-state and abstract-state dimensions.
    approach : str
        One of :data:`APPROACHES`.
    task : str
        The task size.
    finished : bool
        Whether the run finished within the cap.
    cap_s : float
        The time cap (s).
    time_s : float
        Wall-clock time of the run (s, on the machine that ran it).
    peak_mib : float
        Peak traced memory (MiB; NaN if not measured).
    n_sets, n_pieces, n_facets : int or None
        Size of the tree (None for the MILP or when unfinished).
    initial_volume : float or None
        Volume of the guaranteed initial set.
    eps : float
        ε of the hierarchical approach.
    note : str
        What happened.
    """

    dims: int
    n_x: int
    n_z: int
    approach: str
    task: str
    finished: bool
    cap_s: float
    time_s: float
    peak_mib: float
    n_sets: int | None
    n_pieces: int | None
    n_facets: int | None
    initial_volume: float | None
    eps: float
    note: str

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (for tables and JSON).

        The row as a plain dict (for a DataFrame).

        Returns
        -------
        dict
        """
        return asdict(self)


def _prepare(dims: int, task: str) -> dict[str, Any]:
    """Systems, interface design, ε and the task (not part of the measurement)."""
    # imports are not part of the measurement
    importlib.import_module("hierstl.milp")
    importlib.import_module("hierstl.ttlt")
    from hierstl.examples.double_integrator import (
        design_tracking_interface,
        double_integrator,
        single_integrator,
    )

    phi, regions, z0 = study_task(dims, task)
    con = double_integrator(dims)
    ab = single_integrator(dims, speed=1.0)
    eps = design_tracking_interface(con, ab).certificate.eps
    return {"phi": phi, "z0": z0, "con": con, "ab": ab, "eps": eps, "dims": dims}


def _build(prep: dict[str, Any], approach: str) -> dict[str, Any]:
    """Run one approach on prepared data; returns sizes and the initial-set volume."""
    phi, con, ab, eps, z0, dims = (prep[k] for k in ("phi", "con", "ab", "eps", "z0", "dims"))
    t0 = time.perf_counter()
    if approach == "direct":
        from hierstl.ttlt import construct_concrete

        tree = construct_concrete(con, phi)
        elapsed = time.perf_counter() - t0
        S = tree.satisfiable_set()
        M = np.vstack([np.eye(dims), np.zeros((dims, dims))])  # p ↦ (p, 0)
        out = {"tree": tree, "start": S.preimage(M), "eps": eps}
    elif approach == "hierarchical":
        from hierstl.ttlt import construct_abstract

        tree = construct_abstract(ab, phi.tighten(eps))
        elapsed = time.perf_counter() - t0
        out = {"tree": tree, "start": tree.satisfiable_set(), "eps": eps}
    elif approach == "milp":
        from hierstl.milp import milp_initialize

        prog = milp_initialize(ab, phi, eps, terminal="hold", objective="feasibility",
                               input_weight=0.0, initial_set=z0)
        plan = prog.solve(z0)
        elapsed = time.perf_counter() - t0
        out = {"plan": plan, "eps": eps, "stats": prog.stats}
    else:
        raise ValueError(f"approach must be one of {APPROACHES}, got {approach!r}")
    out["time_s"] = elapsed
    return out


def _summarize(res: dict[str, Any]) -> dict[str, Any]:
    row: dict[str, Any] = {"time_s": res["time_s"], "eps": res["eps"]}
    if "tree" in res:
        size = tree_size(res["tree"])
        row.update(n_sets=size.n_sets, n_pieces=size.n_pieces, n_facets=size.n_facets)
        start = res["start"]
        row["initial_volume"] = float(start.volume()) if not start.is_empty() else 0.0
        row["note"] = f"tree {res['tree'].approximation.name}"
    else:
        st = res["stats"]
        plan = res["plan"]
        row.update(n_sets=None, n_pieces=None, n_facets=None, initial_volume=None,
                   note=f"one plan from z0: {st.n_binary} binaries, {st.n_rows} rows, "
                        f"rho(phi^eps) = {plan.robustness:.3g}")
    return row


#: Address-space cap of each measurement child (bytes): a runaway set computation then fails
#: with a clean ``MemoryError`` (reported as "failed: MemoryError …") instead of waking the
#: kernel's OOM killer, which may pick another process of the machine.
CHILD_MEMORY_CAP = 8 * 2**30


def _measure(dims: int, approach: str, task: str, traced: bool) -> dict[str, Any]:
    """One measurement (runs in the child of :func:`_in_child`)."""
    prep = _prepare(dims, task)
    if traced:
        tracemalloc.start()
    res = _build(prep, approach)
    peak = tracemalloc.get_traced_memory()[1] / 2**20 if traced else float("nan")
    if traced:
        tracemalloc.stop()
    row = _summarize(res)
    row["peak_mib"] = peak
    return row


def _in_child(dims: int, approach: str, task: str, traced: bool, cap_s: float):
    """``(("ok", row) | ("error", text) | None for over the cap, wall seconds)`` of one
    measurement in a forked child (:func:`hierstl.isolation.run_in_child`)."""
    outcome = run_in_child(_measure, (dims, approach, task, traced), timeout=cap_s,
                           start_method="fork", memory_limit=CHILD_MEMORY_CAP,
                           name=f"hierstl-complexity-{approach}-{dims}")
    if outcome.status == "timeout":
        return None, outcome.seconds
    if outcome.ok:
        return ("ok", outcome.value), outcome.seconds
    return ("error", outcome.message), outcome.seconds


def run_approach(
    dims: int, approach: str, task: str = "full", cap_s: float = 120.0,
    measure_memory: bool = True,
) -> StudyRow:
    """One measurement in a forked process (time run, then a tracemalloc run for memory).

    Parameters
    ----------
    dims : int
        Output dimension.
    approach : str
        One of :data:`APPROACHES`.
    task : str
        The task size.
    cap_s : float
        Time cap (s); the process is killed at the cap.
    measure_memory : bool
        Also run under tracemalloc for the peak memory.

    Returns
    -------
    StudyRow
    """
    if approach not in APPROACHES:
        raise ValueError(f"run_approach: approach must be one of {APPROACHES}, got {approach!r}")
    if not (isinstance(cap_s, (int, float)) and cap_s > 0 and math.isfinite(cap_s)):
        raise ValueError(f"run_approach: cap_s must be a finite number > 0, got {cap_s!r}")
    base: dict[str, Any] = dict(dims=int(dims), n_x=2 * int(dims), n_z=int(dims),
                                approach=approach, task=task, cap_s=float(cap_s))
    msg, wall = _in_child(dims, approach, task, False, cap_s)
    if msg is None:
        return StudyRow(**base, finished=False, time_s=wall, peak_mib=float("nan"),
                        n_sets=None, n_pieces=None, n_facets=None, initial_volume=None,
                        eps=float("nan"), note=f"did not finish within {cap_s:g} s")
    if msg[0] == "error":
        return StudyRow(**base, finished=False, time_s=wall, peak_mib=float("nan"),
                        n_sets=None, n_pieces=None, n_facets=None, initial_volume=None,
                        eps=float("nan"), note=f"failed: {msg[1]}")
    row = msg[1]
    peak = float("nan")
    if measure_memory:
        mmsg, _ = _in_child(dims, approach, task, True, max(cap_s, 4 * row["time_s"] + 5))
        if mmsg is not None and mmsg[0] == "ok":
            peak = mmsg[1]["peak_mib"]
    row["peak_mib"] = peak
    return StudyRow(**base, finished=True, **row)


def complexity_study(
    dims: tuple[int, ...] = (1, 2, 3),
    approaches: tuple[str, ...] = APPROACHES,
    task: str = "full",
    cap_s: float = 120.0,
    measure_memory: bool = True,
) -> list[StudyRow]:
    """The sweep: one :class:`StudyRow` per (dimension, approach), in order.

    A direct run that exceeded the cap at dimension d is not retried at larger d (reported as
    not finished, with the cap).

    Parameters
    ----------
    dims : tuple of int
        Output dimensions.
    approaches : tuple of str
        Approaches of :data:`APPROACHES`.
    task : str
        The task size.
    cap_s : float
        Time cap per run (s).
    measure_memory : bool
        Also measure peak memory.

    Returns
    -------
    list of StudyRow
    """
    rows: list[StudyRow] = []
    skip: set[str] = set()
    for d in dims:
        for a in approaches:
            if a in skip:
                rows.append(StudyRow(d, 2 * d, d, a, task, False, float(cap_s), float("nan"),
                                     float("nan"), None, None, None, None, float("nan"),
                                     f"not run: did not finish within {cap_s:g} s at a lower "
                                     "dimension"))
                continue
            row = run_approach(d, a, task, cap_s, measure_memory)
            if not row.finished and row.note.startswith("did not finish"):
                skip.add(a)
            rows.append(row)
    return rows
