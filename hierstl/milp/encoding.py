"""Encoding of STL robustness as mixed-integer linear constraints (Sadraddini & Belta [22]).

The model of :class:`hierstl.milp.StlMilp` is assembled by a :class:`ModelBuilder` (columns,
rows, costs as sparse triplets). Each (subformula, step) pair the robust semantics
(Definition 2.2) reads gets a column that is a lower bound of its robustness
(:class:`RobustnessEncoding`: ∧ as ``r ≤ r_j``, ∨ with binaries and big-M constants from the
interval bounds of the states, atoms as affine rows); the polyhedral safety conjuncts every
satisfying plan meets (:func:`implied_constraints`) clip those interval bounds
(:func:`state_bounds`). The package docstring (:mod:`hierstl.milp`) states the encoding and its
soundness.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import sparse

from hierstl import stl
from hierstl.errors import MilpError, MilpInfeasibleError, UnboundedFormulaError
from hierstl.sets import Polytope

__all__ = [
    "ImpliedConstraint",
    "ModelBuilder",
    "RobustnessEncoding",
    "horizon_steps",
    "implied_constraints",
    "polygon_directions",
    "state_bounds",
    "subformula_text",
]

_INF = math.inf
#: Matrix coefficients with |a| ≤ _TINY are dropped (HiGHS would drop them below 1e-9 anyway;
#: with states of magnitude ≤ 1e3 this changes a row by ≤ 1e-9, below the solver tolerance).
_TINY = 1e-12

#: ``(k0, k1, H, h, text)``: ``H z_k ≤ h`` for k0 ≤ k ≤ k1, from the conjunct ``text``.
ImpliedConstraint = tuple[int, int, np.ndarray, np.ndarray, str]


def subformula_text(f: stl.Formula) -> str:
    """The text of a subformula for messages (its ``repr`` if it cannot be printed).

    Parameters
    ----------
    f : Formula
        Any formula.

    Returns
    -------
    str
        ``format_formula(f)``, or ``repr(f)``.
    """
    try:
        return stl.format_formula(f)
    except Exception:  # pragma: no cover - printing must never hide the real error
        return repr(f)


def polygon_directions(n: int) -> np.ndarray:
    """Unit directions of a regular n-gon (angles 2πj/n), the facets of the norm-ball polygons.

    Parameters
    ----------
    n : int
        Number of directions.

    Returns
    -------
    numpy.ndarray
        ``(n, 2)`` unit vectors.
    """
    ang = 2.0 * np.pi * np.arange(n) / n
    return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def horizon_steps(f: stl.Formula, period: float, hold: bool) -> int:
    """Largest step offset the robust semantics of ``f`` reads (unbounded b → a under hold).

    Parameters
    ----------
    f : Formula
        A PNF formula.
    period : float
        Sampling period Δ.
    hold : bool
        Whether unbounded intervals are allowed (terminal hold: they count with their left end).

    Returns
    -------
    int
        The number of steps N the encoding needs.

    Raises
    ------
    UnboundedFormulaError
        An interval is unbounded and ``hold`` is false.
    MilpError
        A node is not PNF.
    """
    if isinstance(f, (stl.Atom, stl.TrueFormula, stl.FalseFormula)):
        return 0
    if isinstance(f, (stl.And, stl.Or)):
        return max(horizon_steps(c, period, hold) for c in f.children)
    if isinstance(f, (stl.Eventually, stl.Always, stl.Until, stl.Release)):
        lo, hi = f.interval.steps(period)
        if not f.interval.bounded:
            if not hold:
                raise UnboundedFormulaError(
                    f"the MILP backend needs a bounded formula: subformula "
                    f"'{subformula_text(f)}' has the unbounded interval {f.interval}; bound it "
                    "or pass terminal='hold' (plan to an equilibrium of the abstract system and "
                    "hold it)"
                )
            hi = lo
        reach = max(int(hi), int(lo))
        return reach + max(horizon_steps(c, period, hold) for c in f.children)
    raise MilpError(
        f"the MILP backend accepts PNF formulas only; got node {type(f).__name__} in "
        f"'{subformula_text(f)}' (call formula.to_pnf())"
    )


class ModelBuilder:
    """Collects columns and rows of the MILP (sparse triplets); coefficients ``|a| ≤ 1e-12``
    are dropped."""

    def __init__(self) -> None:
        self.lb: list[float] = []
        self.ub: list[float] = []
        self.cost: list[float] = []
        self.integer: list[bool] = []
        self.rows_i: list[np.ndarray] = []
        self.rows_j: list[np.ndarray] = []
        self.rows_v: list[np.ndarray] = []
        self.row_lo: list[float] = []
        self.row_hi: list[float] = []

    @property
    def n_cols(self) -> int:
        return len(self.lb)

    @property
    def n_rows(self) -> int:
        return len(self.row_lo)

    def cols(self, n: int, lb: Any, ub: Any, integer: bool = False) -> np.ndarray:
        """``n`` new columns (variables) with bounds ``lb ≤ x ≤ ub``; their indices.

        Parameters
        ----------
        n : int
            Number of columns.
        lb, ub : float or array_like
            Lower and upper bounds (a scalar for all ``n``, or one per column).
        integer : bool, default False
            Whether the columns are integer.

        Returns
        -------
        numpy.ndarray
            The indices of the new columns.
        """
        start = self.n_cols
        self.lb.extend(np.broadcast_to(np.asarray(lb, float), (n,)).tolist())
        self.ub.extend(np.broadcast_to(np.asarray(ub, float), (n,)).tolist())
        self.cost.extend([0.0] * n)
        self.integer.extend([integer] * n)
        return np.arange(start, start + n)

    def row(self, cols: Any, vals: Any, lo: float, hi: float) -> int:
        """One row ``lo ≤ Σ vals·x[cols] ≤ hi`` (negligible entries left out); its index.

        Parameters
        ----------
        cols : array_like of int
            Column indices.
        vals : array_like of float
            The coefficients, one per column.
        lo, hi : float
            The row's bounds (``±inf`` for a one-sided row).

        Returns
        -------
        int
            The index of the row.
        """
        r = self.n_rows
        cols = np.asarray(cols, dtype=np.int64).reshape(-1)
        vals = np.asarray(vals, dtype=float).reshape(-1)
        keep = np.abs(vals) > _TINY
        self.rows_i.append(np.full(int(keep.sum()), r, dtype=np.int64))
        self.rows_j.append(cols[keep])
        self.rows_v.append(vals[keep])
        self.row_lo.append(lo)
        self.row_hi.append(hi)
        return r

    def rows(self, A: np.ndarray, cols: np.ndarray, lo: npt.ArrayLike,
             hi: npt.ArrayLike) -> np.ndarray:
        """Rows ``lo ≤ A x[cols] ≤ hi`` (dense A, one row per line; a scalar bound repeats).

        Parameters
        ----------
        A : numpy.ndarray
            ``(m, len(cols))`` coefficients.
        cols : numpy.ndarray
            The columns the rows read.
        lo, hi : numpy.ndarray or float
            The bounds of each row.

        Returns
        -------
        numpy.ndarray
            The indices of the ``m`` new rows.
        """
        A = np.asarray(A, dtype=float)
        first = self.n_rows
        m = A.shape[0]
        ii, jj = np.nonzero(np.abs(A) > _TINY)
        self.rows_i.append(first + ii.astype(np.int64))
        self.rows_j.append(np.asarray(cols, dtype=np.int64)[jj])
        self.rows_v.append(A[ii, jj])
        self.row_lo.extend(np.broadcast_to(np.asarray(lo, float), (m,)).tolist())
        self.row_hi.extend(np.broadcast_to(np.asarray(hi, float), (m,)).tolist())
        return np.arange(first, first + m)

    def sparse_rows(self, i: np.ndarray, j: np.ndarray, v: np.ndarray, lo: np.ndarray,
                    hi: np.ndarray) -> np.ndarray:
        """A block of rows ``lo[r] ≤ Σ_k v_k x[j_k] (over i_k = r) ≤ hi[r]`` from triplets.

        Parameters
        ----------
        i : (K,) int array
            Row of each entry within the block, 0 … len(lo) − 1.
        j : (K,) int array
            Column of each entry.
        v : (K,) array
            Value of each entry.
        lo, hi : (R,) arrays
            Row bounds.

        Returns
        -------
        numpy.ndarray
            The rows' indices.
        """
        first = self.n_rows
        v = np.asarray(v, dtype=float)
        keep = np.abs(v) > _TINY
        self.rows_i.append(first + np.asarray(i, dtype=np.int64)[keep])
        self.rows_j.append(np.asarray(j, dtype=np.int64)[keep])
        self.rows_v.append(v[keep])
        lo, hi = np.asarray(lo, float).reshape(-1), np.asarray(hi, float).reshape(-1)
        self.row_lo.extend(lo.tolist())
        self.row_hi.extend(hi.tolist())
        return np.arange(first, first + lo.size)

    def matrix(self) -> sparse.csc_matrix:
        i = np.concatenate(self.rows_i) if self.rows_i else np.zeros(0, np.int64)
        j = np.concatenate(self.rows_j) if self.rows_j else np.zeros(0, np.int64)
        v = np.concatenate(self.rows_v) if self.rows_v else np.zeros(0)
        return sparse.csc_matrix((v, (i, j)), shape=(self.n_rows, self.n_cols))


def implied_constraints(formula: stl.Formula, C: np.ndarray, period: float,
                        horizon: int) -> list[ImpliedConstraint]:
    """Polyhedral state constraints every satisfying plan meets (package docstring).

    Top-level conjuncts G_I ψ (and plain atoms, at k = 0) with ψ a conjunction of affine
    atoms and non-negated region atoms give ``H z_k ≤ h`` for the steps k of I.

    Parameters
    ----------
    formula : Formula
        The PNF formula.
    C : numpy.ndarray
        Output matrix (q = C z), ``(n_y, n_z)``.
    period : float
        Sampling period Δ.
    horizon : int
        N, the last step of the plan.

    Returns
    -------
    list of ImpliedConstraint
        ``(k0, k1, H, h, text)`` per conjunct that gives rows.
    """
    n_y = C.shape[0]
    f = formula
    conj = list(f.children) if isinstance(f, stl.And) else [f]
    out = []
    for c in conj:
        if isinstance(c, stl.Always):
            lo, hi = c.interval.steps(period)
            k0, k1 = int(lo), (horizon if not c.interval.bounded else min(int(hi), horizon))
            body = c.child
        else:
            k0, k1, body = 0, 0, c
        atoms = list(body.children) if isinstance(body, stl.And) else [body]
        rows, rhs = [], []
        for a in atoms:
            if not isinstance(a, stl.Atom):
                continue
            fn, sgn, m = a.function, (-1.0 if a.negated else 1.0), a.margin
            if isinstance(fn, stl.AffineFunction):
                vec = np.zeros(n_y)
                vec[: len(fn.a)] = fn.a
                rows.append(-sgn * (C.T @ vec))
                rhs.append(sgn * fn.b - m)
            elif isinstance(fn, stl.RegionFunction) and not a.negated:
                An, bn = fn.normalized
                rows.extend(An @ C)
                rhs.extend(bn - m)
        if rows and k0 <= k1:
            out.append((k0, k1, np.asarray(rows), np.asarray(rhs), subformula_text(c)))
    return out


def state_bounds(dynamics: tuple[np.ndarray, np.ndarray, np.ndarray], U: Polytope,
                 implied: list[ImpliedConstraint],
                 anchors: list[tuple[int, np.ndarray, np.ndarray]], horizon: int,
                 formula: stl.Formula) -> tuple[np.ndarray, np.ndarray]:
    """Boxes containing every reachable z_k, k = 0 … N, that meets the implied constraints
    (interval arithmetic, clipped by the constraints' bounding boxes).

    Parameters
    ----------
    dynamics : tuple of numpy.ndarray
        ``(A, B, c)`` of z⁺ = A z + B v + c.
    U : Polytope
        The (bounded) input set U′.
    implied : list of ImpliedConstraint
        From :func:`implied_constraints`.
    anchors : list of tuple
        ``(k0, lo, hi)``: the state at step k0 lies in the box [lo, hi] (the first one: the
        initial states).
    horizon : int
        N.
    formula : Formula
        The formula (named in the error).

    Returns
    -------
    tuple of numpy.ndarray
        ``(lo, hi)``, each ``(N + 1, n_z)``, padded against rounding.

    Raises
    ------
    MilpInfeasibleError
        No trajectory meets the implied constraints at some step (certified).
    MilpError
        The bounds overflow (unstable dynamics over the horizon).
    """
    A, B, c = dynamics
    n_z = A.shape[0]
    ulo, uhi = U.bounds()
    umid, urad = (uhi + ulo) / 2, (uhi - ulo) / 2
    absA, absB = np.abs(A), np.abs(B)
    clo = np.full((horizon + 1, n_z), -np.inf)
    chi = np.full((horizon + 1, n_z), np.inf)
    for k0, k1, H, h, _ in implied:
        blo, bhi = Polytope(H, h).bounds()
        clo[k0 : k1 + 1] = np.maximum(clo[k0 : k1 + 1], blo)
        chi[k0 : k1 + 1] = np.minimum(chi[k0 : k1 + 1], bhi)
    lo = np.full((horizon + 1, n_z), np.inf)
    hi = np.full((horizon + 1, n_z), -np.inf)
    for k0, alo, ahi in anchors:
        mid, rad = (ahi + alo) / 2, (ahi - alo) / 2
        for k in range(k0, horizon + 1):
            l_k = np.maximum(mid - rad, clo[k]) if k > k0 else mid - rad
            u_k = np.minimum(mid + rad, chi[k]) if k > k0 else mid + rad
            if np.any(l_k > u_k):
                break  # this anchor cannot meet the implied constraints at step k
            lo[k] = np.minimum(lo[k], l_k)
            hi[k] = np.maximum(hi[k], u_k)
            mid, rad = (u_k + l_k) / 2, (u_k - l_k) / 2
            mid = A @ mid + B @ umid + c
            rad = absA @ rad + absB @ urad
    empty = np.flatnonzero(np.any(lo > hi, axis=1))
    if empty.size:
        text = subformula_text(formula)
        raise MilpInfeasibleError(
            f"'{text}' is unsatisfiable from the initial states considered: no trajectory "
            f"meets the safety conjuncts at step {int(empty[0])}", text, "certified",
            -_INF, -_INF)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise MilpError("state bounds overflowed (unstable abstract dynamics over the horizon)")
    # guard against rounding in the big-M constants
    pad = 1e-9 * (1.0 + np.abs(lo) + np.abs(hi))
    return lo - pad, hi + pad


class RobustnessEncoding:
    """Columns that bound the robustness of every (subformula, step) pair from below.

    Adds columns and rows to ``builder`` as :meth:`encode` is called (memoized per
    (subformula, step) and per (atom, step)). Soundness (package docstring): every feasible
    point has ``r ≤ ρ``, and for a fixed trajectory the largest feasible ``r`` equals ρ for
    affine and region atoms; norm-ball atoms use the inscribed polygon (INNER).

    Parameters
    ----------
    builder : ModelBuilder
        The model under construction (holds the columns' bounds, read for big-M constants).
    z_cols : numpy.ndarray
        ``(N + 1, n_z)`` column indices of the states.
    z_bounds : tuple of numpy.ndarray
        ``(lo, hi)`` state boxes from :func:`state_bounds`.
    C : numpy.ndarray
        Output matrix, ``(n_y, n_z)``.
    period : float
        Sampling period Δ.
    horizon : int
        N.
    hold : bool
        Terminal hold: steps past N read step N (constant tail).
    norm_sides : int
        Number of sides of the polygon that replaces a norm ball.
    """

    def __init__(self, builder: ModelBuilder, z_cols: np.ndarray,
                 z_bounds: tuple[np.ndarray, np.ndarray], C: np.ndarray, *, period: float,
                 horizon: int, hold: bool, norm_sides: int) -> None:
        self._b = builder
        self.z_cols = z_cols
        self._zlo, self._zhi = z_bounds
        self.C = C
        self.n_y = C.shape[0]
        self.period = period
        self.N = horizon
        self.hold = hold
        self.norm_sides = norm_sides
        self._cache: dict[tuple[int, int], Any] = {}
        self._atom_cache: dict[tuple[Any, int], Any] = {}
        self._cheb_cache: dict[int, float] = {}
        self._keep: list[Any] = []  # keep ids of cached regions alive

    def _t(self, k: int) -> int:
        """Clamp a step to N under the terminal hold (constant tail)."""
        if k > self.N:
            if self.hold:
                return self.N
            raise AssertionError("step past the horizon in a bounded encoding")  # pragma: no cover
        return k

    def encode(self, f: stl.Formula, k: int) -> Any:
        """The robustness of ``f`` at step k: a column index (a lower bound of ρ^f(q, τ_k)),
        ``inf`` (always true) or ``-inf`` (no sample satisfies it); memoized.

        Parameters
        ----------
        f : Formula
            A PNF subformula (kept alive by the caller: the memo is keyed by ``id``).
        k : int
            Step.

        Returns
        -------
        int or float
            Column index, or ``±inf``.

        Raises
        ------
        MilpError
            An unsupported node.
        """
        k = self._t(k)
        key = (id(f), k)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        out = self._enc_raw(f, k)
        self._cache[key] = out
        return out

    def _window(self, f: Any, k: int) -> list[int]:
        lo, hi = f.interval.steps(self.period)
        if not f.interval.bounded:
            top = max(k + lo, self.N)
        else:
            top = k + int(hi)
        if top < k + lo:
            return []
        return sorted({self._t(j) for j in range(k + lo, top + 1)})

    def _enc_raw(self, f: stl.Formula, k: int) -> Any:
        if isinstance(f, stl.TrueFormula):
            return _INF
        if isinstance(f, stl.FalseFormula):
            return -_INF
        if isinstance(f, stl.Atom):
            return self._atom(f, k)
        if isinstance(f, stl.And):
            return self._and([self.encode(c, k) for c in f.children])
        if isinstance(f, stl.Or):
            return self._or([self.encode(c, k) for c in f.children])
        if isinstance(f, stl.Eventually):
            return self._or([self.encode(f.child, j) for j in self._window(f, k)])
        if isinstance(f, stl.Always):
            return self._and([self.encode(f.child, j) for j in self._window(f, k)])
        if isinstance(f, (stl.Until, stl.Release)):
            win = self._window(f, k)
            terms = []
            for j in win:
                steps = sorted({self._t(i) for i in range(k, j + 1)})
                left = [self.encode(f.left, i) for i in steps]
                right = self.encode(f.right, j)
                if isinstance(f, stl.Until):
                    terms.append(self._and([right, *left]))
                else:
                    terms.append(self._or([right, *left]))
            return self._or(terms) if isinstance(f, stl.Until) else self._and(terms)
        raise MilpError(f"unsupported node {type(f).__name__} in '{subformula_text(f)}'")

    def _and(self, vals: list[Any]) -> Any:
        if any(v == -_INF for v in vals if isinstance(v, float)):
            return -_INF
        cols = sorted({int(v) for v in vals if not isinstance(v, float)})
        if not cols:
            return _INF
        if len(cols) == 1:
            return cols[0]
        lbs = [self._b.lb[c] for c in cols]
        ubs = [self._b.ub[c] for c in cols]
        r = int(self._b.cols(1, min(lbs), min(ubs))[0])
        for c in cols:
            self._b.row([r, c], [1.0, -1.0], -np.inf, 0.0)
        return r

    def _or(self, vals: list[Any]) -> Any:
        if any(v == _INF for v in vals if isinstance(v, float)):
            return _INF
        cols = sorted({int(v) for v in vals if not isinstance(v, float)})
        if not cols:
            return -_INF
        if len(cols) == 1:
            return cols[0]
        lbs = [self._b.lb[c] for c in cols]
        ubs = [self._b.ub[c] for c in cols]
        lb_r, ub_r = max(lbs), max(ubs)
        r = int(self._b.cols(1, lb_r, ub_r)[0])
        bins = self._b.cols(len(cols), 0.0, 1.0, integer=True)
        for c, b, lbc in zip(cols, bins, lbs, strict=True):
            M = max(ub_r - lbc, 0.0)
            # r − x_c + M b ≤ M
            self._b.row([r, c, int(b)], [1.0, -1.0, M], -np.inf, M)
        self._b.row(bins, np.ones(len(cols)), 1.0, np.inf)
        return r

    def _affine_var(self, coef_z: np.ndarray, const: float, k: int) -> int:
        """A column r with r ≤ coef_z·z_k + const, bounds from the state box."""
        mid = (self._zhi[k] + self._zlo[k]) / 2
        rad = (self._zhi[k] - self._zlo[k]) / 2
        centre = float(coef_z @ mid + const)
        spread = float(np.abs(coef_z) @ rad)
        lb, ub = centre - spread, centre + spread
        pad = 1e-9 * (1.0 + abs(lb) + abs(ub))
        r = int(self._b.cols(1, lb - pad, ub + pad)[0])
        cols = np.concatenate([[r], self.z_cols[k]])
        self._b.row(cols, np.concatenate([[1.0], -coef_z]), -np.inf, const)
        return r

    def _atom(self, atom: stl.Atom, k: int) -> Any:
        key = (atom.key, k)
        hit = self._atom_cache.get(key)
        if hit is not None:
            return hit
        fn, s, m = atom.function, (-1.0 if atom.negated else 1.0), atom.margin
        C = self.C
        if isinstance(fn, stl.AffineFunction):
            a = np.zeros(self.n_y)
            a[: len(fn.a)] = fn.a
            out = self._affine_var(s * (C.T @ a), s * fn.b - m, k)
        elif isinstance(fn, stl.RegionFunction):
            An, bn = fn.normalized
            # value_i = b̂_i − Â_i q (min over i); negated: Â_i q − b̂_i (max over i)
            facets = [self._affine_var(-s * (C.T @ An[i]), s * bn[i] - m, k)
                      for i in range(len(bn))]
            if atom.negated:
                out = self._or(facets)
            else:
                out = self._and(facets)
                # max_q min_i (b̂_i − Â_i q) is the Chebyshev radius of the region: a valid
                # upper bound of the atom much smaller than the facet-wise bounds
                cap = self._chebyshev(fn) - m
                if isinstance(out, int) and cap < self._b.ub[out]:
                    self._b.ub[out] = max(cap, self._b.lb[out])
        else:  # NormBallFunction, n_y ≤ 2 (_check_atoms refused every other function)
            if not isinstance(fn, stl.NormBallFunction):
                raise MilpError(f"atom {stl.format_formula(atom)}: unsupported predicate "
                                f"{type(fn).__name__}")
            c = np.zeros(self.n_y) if fn.center is None else np.asarray(fn.center, float)
            D = np.array([[1.0], [-1.0]]) if self.n_y == 1 else polygon_directions(self.norm_sides)
            sec = 1.0 if self.n_y == 1 else 1.0 / math.cos(math.pi / self.norm_sides)
            if not atom.negated:
                # R − ‖q − c‖ − m ≥ R − m − sec·d_j·(q − c)
                facets = [self._affine_var(-sec * (C.T @ d), fn.radius - m + sec * float(d @ c),
                                           k) for d in D]
                out = self._and(facets)
            else:
                # ‖q − c‖ − R − m ≥ d_j·(q − c) − R − m
                facets = [self._affine_var(C.T @ d, -float(d @ c) - fn.radius - m, k)
                          for d in D]
                out = self._or(facets)
        self._atom_cache[key] = out
        return out

    def _chebyshev(self, fn: stl.RegionFunction) -> float:
        """Chebyshev radius of the region {q : A q ≤ b} (−inf if empty, inf if unbounded)."""
        key = id(fn)
        cache = self._cheb_cache
        if key not in cache:
            An, bn = fn.normalized
            P = Polytope(An, bn)
            if P.is_empty():
                cache[key] = -_INF
            elif not P.is_bounded():
                cache[key] = _INF
            else:
                cache[key] = float(P.chebyshev_ball().radius)
            self._keep.append(fn)
        return cache[key]
