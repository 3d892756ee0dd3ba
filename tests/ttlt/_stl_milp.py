"""Independent oracle for any bounded PNF formula: mixed-integer feasibility of "some input
sequence in the box satisfies φ from z0" for z⁺ = A z + B v + c, y = z.

The standard recursive encoding (one binary b per subformula and step, b = 1 ⇒ the subformula
holds there; b of the root at step 0 fixed to 1), solved with HiGHS through scipy.optimize.milp.
Feasible iff a satisfying input sequence exists (the binaries may take the truth values). Atoms
are encoded from their predicate functions (region rows, affine functions) with big-M rows — no
part of hierstl's construction (no leaf sets, no domain) is used. Strict atoms are taken closed
(the tTLT uses closures too; sampled states are kept away from boundaries by the tests).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp

from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    Eventually,
    FalseFormula,
    Or,
    RegionFunction,
    Release,
    TrueFormula,
    Until,
)


class _Program:
    def __init__(self, A, B, c, v_lo, v_hi, z0, N, big_m):
        A = np.asarray(A, float)
        B = np.asarray(B, float)
        n, m = B.shape
        c = np.zeros(n) if c is None else np.asarray(c, float)
        self.nv = N * m
        self.Lz = np.zeros((N + 1, n, self.nv))
        self.dz = np.zeros((N + 1, n))
        self.dz[0] = z0
        for t in range(1, N + 1):
            self.Lz[t] = A @ self.Lz[t - 1]
            self.Lz[t][:, (t - 1) * m:t * m] += B
            self.dz[t] = A @ self.dz[t - 1] + c
        self.N = N
        self.M = big_m
        self.lo = list(np.tile(v_lo, N))
        self.hi = list(np.tile(v_hi, N))
        self.integrality = [0] * self.nv
        self.rows: list[tuple[dict[int, float], float, float]] = []
        self.memo: dict[tuple[int, int], int] = {}
        self.keep: list = []

    def new_bin(self) -> int:
        self.integrality.append(1)
        self.lo.append(0.0)
        self.hi.append(1.0)
        return len(self.integrality) - 1

    def const(self, value: bool) -> int:
        b = self.new_bin()
        self.rows.append(({b: 1.0}, float(value), float(value)))
        return b

    def row_implied(self, b: int, a: np.ndarray, rhs: float, t: int) -> None:
        """b = 1 ⇒ a·z_t ≤ rhs."""
        coef = a @ self.Lz[t]
        r = {k: float(coef[k]) for k in np.flatnonzero(coef)}
        r[b] = self.M
        self.rows.append((r, -np.inf, rhs - float(a @ self.dz[t]) + self.M))

    def atom(self, f: Atom, t: int) -> int:
        g = f.function
        b = self.new_bin()
        if isinstance(g, RegionFunction):
            An, bn = g.normalized
            if not f.negated:  # b̂_i − Â_i y − m ≥ 0 for all i
                for ai, bi in zip(An, bn, strict=True):
                    self.row_implied(b, ai, bi - f.margin, t)
            else:  # −(b̂_i − Â_i y) − m ≥ 0 for some i  (closure)
                sel = [self.new_bin() for _ in bn]
                self.rows.append(({b: -1.0, **{s: 1.0 for s in sel}}, 0.0, np.inf))
                for s, ai, bi in zip(sel, An, bn, strict=True):
                    self.row_implied(s, -ai, -bi - f.margin, t)
            return b
        if isinstance(g, AffineFunction):
            a = np.zeros(self.Lz.shape[1])
            a[: len(g.a)] = g.a
            sign = -1.0 if f.negated else 1.0  # sign (a·y + b) − m ≥ 0
            self.row_implied(b, -sign * a, sign * g.b - f.margin, t)
            return b
        raise TypeError(f"oracle: unsupported predicate {type(g).__name__}")

    def enc(self, f, t: int) -> int:
        key = (id(f), t)
        if key in self.memo:
            return self.memo[key]
        self.keep.append(f)
        if t > self.N:
            raise ValueError("oracle: horizon too short")
        if isinstance(f, TrueFormula):
            b = self.const(True)
        elif isinstance(f, FalseFormula):
            b = self.const(False)
        elif isinstance(f, Atom):
            b = self.atom(f, t)
        elif isinstance(f, And):
            b = self.new_bin()
            for ch in f.children:
                self.rows.append(({b: 1.0, self.enc(ch, t): -1.0}, -np.inf, 0.0))
        elif isinstance(f, Or):
            b = self.new_bin()
            kids = [self.enc(ch, t) for ch in f.children]
            self.rows.append(({b: -1.0, **{k: 1.0 for k in kids}}, 0.0, np.inf))
        elif isinstance(f, Eventually | Always):
            lo, hi = f.interval.steps(1.0 * self.period)
            b = self.new_bin()
            kids = [self.enc(f.child, t + s) for s in range(int(lo), int(hi) + 1)]
            if isinstance(f, Eventually):
                self.rows.append(({b: -1.0, **{k: 1.0 for k in kids}}, 0.0, np.inf))
            else:
                for k in kids:
                    self.rows.append(({b: 1.0, k: -1.0}, -np.inf, 0.0))
        elif isinstance(f, Until):
            lo, hi = f.interval.steps(self.period)
            b = self.new_bin()
            picks = []
            for s in range(int(lo), int(hi) + 1):
                p = self.new_bin()
                picks.append(p)
                self.rows.append(({p: 1.0, self.enc(f.right, t + s): -1.0}, -np.inf, 0.0))
                for r in range(0, s + 1):
                    self.rows.append(({p: 1.0, self.enc(f.left, t + r): -1.0}, -np.inf, 0.0))
            self.rows.append(({b: -1.0, **{p: 1.0 for p in picks}}, 0.0, np.inf))
        elif isinstance(f, Release):
            lo, hi = f.interval.steps(self.period)
            b = self.new_bin()
            for s in range(int(lo), int(hi) + 1):
                # b ⇒ φ₂(t+s) ∨ ∃r ∈ [0, s]: φ₁(t+r)
                kids = [self.enc(f.right, t + s)] + [self.enc(f.left, t + r) for r in range(s + 1)]
                row = {b: -1.0}
                for k in kids:
                    row[k] = row.get(k, 0.0) + 1.0
                self.rows.append((row, 0.0, np.inf))
        else:
            raise TypeError(f"oracle: unsupported node {type(f).__name__}")
        self.memo[key] = b
        return b

    def solve(self, time_limit: float) -> bool:
        cols = len(self.integrality)
        Amat = np.zeros((len(self.rows), cols))
        lo_r, hi_r = [], []
        for i, (r, lo, hi) in enumerate(self.rows):
            for k, v in r.items():
                Amat[i, k] += v
            lo_r.append(lo)
            hi_r.append(hi)
        res = milp(np.zeros(cols), constraints=[LinearConstraint(Amat, lo_r, hi_r)],
                   integrality=np.asarray(self.integrality), bounds=Bounds(self.lo, self.hi),
                   options={"time_limit": time_limit, "presolve": True})
        if res.status not in (0, 2):
            raise RuntimeError(f"MILP oracle did not finish: {res.message}")
        return res.status == 0


def satisfiable(formula, A, B, c, v_lo, v_hi, z0, period: float = 1.0, big_m: float = 1e3,
                time_limit: float = 60.0) -> bool:
    """Whether some input sequence in the box [v_lo, v_hi] satisfies ``formula`` (PNF, bounded)
    from z0 (Definition 2.1, paper until with φ₁ on the closed range)."""
    N = int(round(formula.horizon / period)) + 1
    prog = _Program(A, B, c, v_lo, v_hi, np.asarray(z0, float), N, big_m)
    prog.period = period
    root = prog.enc(formula, 0)
    prog.rows.append(({root: 1.0}, 1.0, 1.0))
    return prog.solve(time_limit)
