"""Independent oracle: mixed-integer feasibility of a task conjunction for z⁺ = A z + B v + c.

Variables v_0 … v_{N−1} (box input set), states z_t affine in them. Every set is a union of
polytopes in state space, encoded with one binary per (step, piece) and big-M rows. Solved with
HiGHS through scipy.optimize.milp. Nothing here uses hierstl's construction.

Spec items (all relative to the start step t0 = 0 of the program):
  ("always", S, lo, hi)           z_t ∈ S for lo ≤ t ≤ hi
  ("eventually", S, lo, hi)       ∃t ∈ [lo, hi]: z_t ∈ S
  ("eventually_always", S, lo, hi, c, d)   ∃t ∈ [lo, hi]: z_{t+s} ∈ S for c ≤ s ≤ d
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp


def _pieces(S):
    return [(np.asarray(p.A, float), np.asarray(p.b, float)) for p in S.pieces
            if not p.is_empty()]


def feasible(A, B, c, v_lo, v_hi, z0, N, spec, big_m=1e3, time_limit=20.0) -> bool:
    """Whether some input sequence in the box satisfies every spec item from z0."""
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n, m = B.shape
    c = np.zeros(n) if c is None else np.asarray(c, float)
    # z_t = Phi_t z0 + sum_s Gam[t, s] v_s + d_t
    Phi = [np.eye(n)]
    for _ in range(N):
        Phi.append(A @ Phi[-1])
    nv = N * m
    Lz = np.zeros((N + 1, n, nv))
    dz = np.zeros((N + 1, n))
    dz[0] = z0
    for t in range(1, N + 1):
        Lz[t] = A @ Lz[t - 1]
        Lz[t][:, (t - 1) * m:t * m] += B
        dz[t] = A @ dz[t - 1] + c
    cols = nv
    rows_A: list[np.ndarray] = []
    rows_lo: list[float] = []
    rows_hi: list[float] = []
    integrality = [0] * nv
    lo = list(np.tile(v_lo, N))
    hi = list(np.tile(v_hi, N))

    def new_bin() -> int:
        nonlocal cols
        integrality.append(1)
        lo.append(0.0)
        hi.append(1.0)
        cols += 1
        return cols - 1

    pending: list[tuple[np.ndarray, float, float]] = []

    def member(S, t: int) -> int:
        """A binary b with b = 1 ⇒ z_t ∈ S."""
        b = new_bin()
        ps = _pieces(S)
        sel = [new_bin() for _ in ps]
        # sum sel = b
        row = {b: -1.0}
        for j in sel:
            row[j] = 1.0
        pending.append((row, 0.0, 0.0))
        for (H, h), j in zip(ps, sel, strict=True):
            for i in range(H.shape[0]):
                # H_i z_t <= h_i + M (1 - sel_j)
                coef = H[i] @ Lz[t]
                r = {k: coef[k] for k in range(nv) if coef[k] != 0.0}
                r[j] = big_m
                pending.append((r, -np.inf, h[i] - H[i] @ dz[t] + big_m))
        return b

    for item in spec:
        kind = item[0]
        if kind == "always":
            _, S, a, b = item
            for t in range(a, b + 1):
                bb = member(S, t)
                pending.append(({bb: 1.0}, 1.0, 1.0))
        elif kind == "eventually":
            _, S, a, b = item
            bs = [member(S, t) for t in range(a, b + 1)]
            pending.append(({k: 1.0 for k in bs}, 1.0, np.inf))
        elif kind == "eventually_always":
            _, S, a, b, cc, d = item
            inside = {t: member(S, t) for t in range(a + cc, b + d + 1)}
            acts = []
            for t in range(a, b + 1):
                act = new_bin()
                acts.append(act)
                for s in range(cc, d + 1):
                    pending.append(({act: 1.0, inside[t + s]: -1.0}, -np.inf, 0.0))
            pending.append(({k: 1.0 for k in acts}, 1.0, np.inf))
        else:  # pragma: no cover
            raise ValueError(kind)
    for row, lo_r, hi_r in pending:
        vec = np.zeros(cols)
        for k, val in row.items():
            vec[k] = val
        rows_A.append(vec)
        rows_lo.append(lo_r)
        rows_hi.append(hi_r)
    Amat = np.zeros((len(rows_A), cols))
    for i, r in enumerate(rows_A):
        Amat[i, :len(r)] = r
    res = milp(
        np.zeros(cols),
        constraints=[LinearConstraint(Amat, rows_lo, rows_hi)],
        integrality=np.asarray(integrality),
        bounds=Bounds(lo, hi),
        options={"time_limit": time_limit, "presolve": True},
    )
    if res.status not in (0, 2):
        raise RuntimeError(f"MILP oracle did not finish: {res.message}")
    return res.status == 0
