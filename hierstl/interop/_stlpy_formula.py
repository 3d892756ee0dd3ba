"""stlpy formulas → hierstl formulas (:func:`from_stlpy`), exact in robustness.

stlpy 0.3.0 represents every formula as a tree of ``STLTree`` nodes (a conjunction or disjunction
of children, child i evaluated at the *relative* time step ``timesteps[i]``) over
``LinearPredicate`` (``a·y − b ≥ 0``) and ``NonlinearPredicate`` (``g(y) ≥ 0``) leaves:
``φ.always(t1, t2)`` is the conjunction of φ at the steps t1…t2, ``φ.eventually`` the
disjunction, and ``φ.until(ψ, t1, t2)`` the disjunction over t′ ∈ [t1, t2] of the conjunction
of φ at t1…t′−1 and ψ at t′. Its robustness ``spec.robustness(y, k)`` is min/max over the children
at ``k + timesteps[i]`` (a (1,)-array; stlpy asserts that the signal is long enough).

Conversion (every rule preserves ρ(y, k) exactly, for every k whose windows lie in the trace):

* ``LinearPredicate(a, b)`` → ``Atom(AffineFunction(a, −b))`` (robustness a·y − b);
* a conjunction ("and", possibly nested) of ≥ 2 linear predicates at one step with unit
  normals ‖a_i‖ = 1 (stlpy's ``inside_rectangle_formula``) → a ``RegionFunction`` atom of
  the polytope {a_i·y ≥ b_i}: its robustness min_i (a_i·y − b_i) is the same number; a disjunction
  ("or", ``outside_rectangle_formula``) → the negated region atom of {a_i·y ≤ b_i}
  (−min_i (b_i − a_i·y) = max_i (a_i·y − b_i));
* ``NonlinearPredicate(g)`` → an atom with g itself as a vectorized ``CallableFunction``
  (Lipschitz constant unknown). stlpy's circle predicate
  (``stlpy.benchmarks.common.inside_circle_formula``: g = r² − ‖y − c‖²) and its negation are
  recognized from their closures and evaluated in closed form (vectorized);
  with ``exact_robustness=False`` they become the *sign-equivalent* Lipschitz-1 norm-ball atom
  r − ‖y − c‖ (same Boolean semantics, different robustness values: what synthesis needs,
  since φ^ε must tighten by a Lipschitz constant);
* an ``STLTree`` node: its children are grouped by (converted) subformula; a group's time steps
  are split into maximal runs of consecutive steps, a run [a, b] with a < b becoming
  ``Always(ψ, [a, b])`` under "and" and ``Eventually(ψ, [a, b])`` under "or"; a single step
  t > 0 becomes the shift ``Always(ψ, [t, t])`` (a one-sample window: exactly ρ^ψ(k + t)).
  Temporal terms with the same interval are then merged
  (G_I ψ₁ ∧ G_I ψ₂ = G_I (ψ₁ ∧ ψ₂), F_I ψ₁ ∨ F_I ψ₂ = F_I (ψ₁ ∨ ψ₂)). This recovers stlpy's
  ``always``/``eventually`` also after ``spec.simplify()`` (which splices nested nodes of the
  same type into their parent) and is the literal fallback otherwise — a conjunction of shifts
  is still exact;
* stlpy's ``until`` pattern (an "or" of "and" nodes φ×(t′−t1), ψ at t1…t′) becomes
  ``Until(φ ∨ ψ, ψ, [0, t2 − t1])``, shifted by t1 when t1 > 0. stlpy's until does not require φ
  at the switching step t′; the paper's (Definition 2.1) does. They have the same robustness
  once the left operand is φ ∨ ψ: for the best t′ of the paper's form, the first step j ≤ t′
  where ψ reaches that value is a stlpy witness with the same value (and conversely any stlpy
  witness is one of the paper's form). A simplified until (nested "and"s spliced) falls back to
  the literal rules above.

Finite traces: stlpy refuses a signal shorter than a window; hierstl truncates windows at the
end of the trace. The two agree at every k with k + horizon < T (checked in the tests).
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np

from hierstl.errors import StlpyConversionError
from hierstl.stl import (
    AffineFunction,
    Always,
    And,
    Atom,
    CallableFunction,
    Eventually,
    Formula,
    Interval,
    NormBallFunction,
    Or,
    RegionFunction,
    Until,
)

__all__ = ["from_stlpy"]



def _stlpy():
    try:
        import stlpy.STL as stl_mod
    except ImportError as exc:  # pragma: no cover - stlpy is installed in the project env
        raise ImportError("hierstl.interop.stlpy needs stlpy==0.3.0 (pip install stlpy==0.3.0)"
                          ) from exc
    return stl_mod


def _code_named(func: Any, name: str) -> Any:
    for const in func.__code__.co_consts:
        if inspect.iscode(const) and const.co_name == name:
            return const
    return None  # pragma: no cover - only if stlpy's source changes


_CODES: dict[str, Any] = {}


def _known_codes() -> dict[str, Any]:
    if not _CODES:
        from stlpy.benchmarks.common import inside_circle_formula

        stl_mod = _stlpy()
        _CODES["circle"] = _code_named(inside_circle_formula, "g")
        _CODES["negation"] = _code_named(stl_mod.NonlinearPredicate.negation, "<lambda>")
    return _CODES


def circle_of(g: Any) -> tuple[tuple[float, float], float, int, int, float] | None:
    """(center, radius, i1, i2, sign) if g is stlpy's circle function or its negation."""
    codes = _known_codes()
    sign = 1.0
    code = getattr(g, "__code__", None)
    while code is not None and code is codes["negation"]:
        inner = inspect.getclosurevars(g).nonlocals.get("self")
        if inner is None or not hasattr(inner, "g"):
            return None
        g, sign = inner.g, -sign
        code = getattr(g, "__code__", None)
    if code is None or code is not codes["circle"]:
        return None
    nl = inspect.getclosurevars(g).nonlocals
    try:
        c = (float(nl["center"][0]), float(nl["center"][1]))
        return c, float(nl["radius"]), int(nl["y1_index"]), int(nl["y2_index"]), sign
    except (KeyError, TypeError, IndexError):  # pragma: no cover - defensive
        return None


class _Converter:
    def __init__(self, outputs: tuple[int, ...] | None, d: int, exact: bool,
                 dt: float = 1.0) -> None:
        self.d = d
        self.dt = dt
        self.outputs = outputs
        self.exact = exact
        self.memo: dict[int, Formula] = {}
        self.keep = list(range(d)) if outputs is None else list(outputs)

    # -- leaves ----------------------------------------------------------------------------
    def _restrict(self, a: np.ndarray, what: str) -> np.ndarray:
        if self.outputs is None:
            return a
        dropped = [i for i in range(self.d) if i not in self.keep and a[i] != 0.0]
        if dropped:
            raise StlpyConversionError(
                f"from_stlpy: {what} depends on signal component(s) {dropped}, which are not "
                f"among outputs={list(self.keep)}")
        return a[self.keep]

    def linear(self, p: Any) -> Formula:
        a = np.asarray(p.a, dtype=float).reshape(-1)
        b = float(np.asarray(p.b, dtype=float).reshape(-1)[0])
        a = self._restrict(a, f"linear predicate {p}")
        return Atom(AffineFunction(tuple(a.tolist()), -b), name=p.name)

    def nonlinear(self, p: Any) -> Formula:
        circle = circle_of(p.g)
        if circle is not None:
            (cx, cy), r, i1, i2, sign = circle
            if self.outputs is not None:
                if i1 not in self.keep or i2 not in self.keep:
                    raise StlpyConversionError(
                        f"from_stlpy: circle predicate {p} reads components {i1}, {i2}, not "
                        f"among outputs={list(self.keep)}")
                i1, i2 = self.keep.index(i1), self.keep.index(i2)
            if not self.exact:
                if (i1, i2) != (0, 1) or len(self.keep) != 2:
                    raise StlpyConversionError(
                        "from_stlpy(exact_robustness=False): a circle predicate becomes a norm "
                        "ball over the whole output, which needs exactly its two components as "
                        f"outputs (got outputs={list(self.keep)})")
                return Atom(NormBallFunction((cx, cy), r), negated=sign < 0, name=p.name)

            def circle_g(y: np.ndarray, cx=cx, cy=cy, r=r, i1=i1, i2=i2, sign=sign):
                return sign * (r * r - (y[..., i1] - cx) ** 2 - (y[..., i2] - cy) ** 2)

            return Atom(CallableFunction(circle_g, name=p.name or "stlpy circle"), name=p.name)
        if self.outputs is not None:
            raise StlpyConversionError(
                f"from_stlpy: nonlinear predicate {p} is an opaque function of the whole "
                "signal; it cannot be restricted to outputs= (pass outputs=None)")
        g, d = p.g, self.d

        def apply(y: np.ndarray, g=g, d=d) -> np.ndarray:
            flat = y.reshape(-1, d)
            vals = np.array([float(np.asarray(g(row)).reshape(-1)[0]) for row in flat])
            return vals.reshape(y.shape[:-1])

        return Atom(CallableFunction(apply, name=p.name or "stlpy g", dimension=d), name=p.name)

    # -- trees -----------------------------------------------------------------------------
    def convert(self, node: Any) -> Formula:
        key = id(node)
        if key in self.memo:
            return self.memo[key]
        stl_mod = _stlpy()
        out: Formula | None
        if isinstance(node, stl_mod.LinearPredicate):
            out = self.linear(node)
        elif isinstance(node, stl_mod.NonlinearPredicate):
            out = self.nonlinear(node)
        elif isinstance(node, stl_mod.STLTree):
            out = self.region(node)
            if out is None:
                out = self.until(node)
            if out is None:
                out = self.tree(node)
        else:
            raise StlpyConversionError(
                f"from_stlpy: expected an stlpy STLFormula (STLTree, LinearPredicate, "
                f"NonlinearPredicate), got {type(node).__name__}")
        self.memo[key] = out
        return out

    def region(self, node: Any) -> Formula | None:
        """A polytope: "and" (inside) or "or" (outside) of ≥ 2 unit-normal linear predicates
        at one step, or None. ρ is the same: min_i (a_i·y − b_i) = g_region(y) for the region
        {−a_i·y ≤ −b_i}, and max_i (a_i·y − b_i) = −g_region(y) for {a_i·y ≤ b_i}."""
        kids = _flat_linear(node, node.combination_type)
        if kids is None or len(kids) < 2:
            return None
        rows = [self._restrict(np.asarray(c.a, float).reshape(-1), f"linear predicate {c}")
                for c in kids]
        if any(float(np.linalg.norm(r)) != 1.0 for r in rows):
            return None
        offs = [float(np.asarray(c.b, float).reshape(-1)[0]) for c in kids]
        inside = node.combination_type == "and"
        A = np.array(rows) * (-1.0 if inside else 1.0)
        b = np.array(offs) * (-1.0 if inside else 1.0)
        name = node.name or _box_name(A, b)
        fn = RegionFunction(tuple(map(tuple, A)), tuple(b), name=name)
        return Atom(fn, negated=not inside, name=name)

    def until(self, node: Any) -> Formula | None:
        """stlpy's ``left.until(right, t1, t2)`` pattern, or None."""
        stl_mod = _stlpy()
        kids = node.subformula_list
        if node.combination_type != "or" or any(t != 0 for t in node.timesteps):
            return None
        if not all(isinstance(c, stl_mod.STLTree) and c.combination_type == "and" for c in kids):
            return None
        right = kids[0].subformula_list[-1]
        t1 = kids[0].timesteps[-1]
        left = kids[1].subformula_list[0] if len(kids) > 1 else None
        for j, c in enumerate(kids):
            subs, ts = c.subformula_list, c.timesteps
            if len(subs) != j + 1 or subs[-1] is not right or ts != list(range(t1, t1 + j + 1)):
                return None
            if any(s is not left for s in subs[:-1]):
                return None
        if left is None:  # until over a single step: right at t1
            return None
        t2 = t1 + len(kids) - 1
        f_left, f_right = self.convert(left), self.convert(right)
        u = Until(Or((f_left, f_right)) if f_left != f_right else f_left, f_right,
                  self.interval(0, t2 - t1))
        return u if t1 == 0 else Always(u, self.interval(t1, t1))

    def interval(self, a: int, b: int) -> Interval:
        """Steps [a, b] as a time interval (hierstl intervals are in time units)."""
        return Interval(a * self.dt, b * self.dt)

    def tree(self, node: Any) -> Formula:
        conj = node.combination_type == "and"
        groups: dict[Formula, list[int]] = {}
        for child, t in zip(node.subformula_list, node.timesteps, strict=True):
            groups.setdefault(self.convert(child), []).append(int(t))
        plain: list[Formula] = []
        timed: dict[tuple[int, int], list[Formula]] = {}
        for f, steps in groups.items():
            for a, b in _runs(sorted(set(steps))):
                if a == b == 0:
                    plain.append(f)
                else:
                    timed.setdefault((a, b), []).append(f)
        terms = list(plain)
        for (a, b), fs in timed.items():
            inner = fs[0] if len(fs) == 1 else (And(tuple(fs)) if conj else Or(tuple(fs)))
            if a == b:
                terms.append(Always(inner, self.interval(a, a)))
            elif conj:
                terms.append(Always(inner, self.interval(a, b)))
            else:
                terms.append(Eventually(inner, self.interval(a, b)))
        if len(terms) == 1:
            return terms[0]
        return And(tuple(terms)) if conj else Or(tuple(terms))


def _box_name(A: np.ndarray, b: np.ndarray) -> str | None:
    """``[lo,hi]x[lo,hi]`` for an axis-aligned box {A y ≤ b} (a display name), else None."""
    lo, hi = {}, {}
    for row, off in zip(A, b, strict=True):
        nz = np.flatnonzero(row)
        if nz.size != 1:
            return None
        i = int(nz[0])
        if row[i] > 0:
            hi[i] = off / row[i]
        else:
            lo[i] = off / row[i]
    axes = sorted(set(lo) | set(hi))
    if set(lo) != set(hi) or len(A) != 2 * len(axes):
        return None
    return "x".join(f"[{lo[i]:.4g},{hi[i]:.4g}]" for i in axes)


def _flat_linear(node: Any, kind: str) -> list[Any] | None:
    """The linear predicates of nested ``kind`` nodes all at step 0 (stlpy's ``a & b & c``
    nests pairs), or None if anything else occurs."""
    stl_mod = _stlpy()
    if isinstance(node, stl_mod.LinearPredicate):
        return [node]
    if (not isinstance(node, stl_mod.STLTree) or node.combination_type != kind
            or any(t != 0 for t in node.timesteps)):
        return None
    out: list[Any] = []
    for c in node.subformula_list:
        sub = _flat_linear(c, kind)
        if sub is None:
            return None
        out.extend(sub)
    return out


def _runs(steps: list[int]) -> list[tuple[int, int]]:
    """Maximal runs of consecutive integers of a sorted list."""
    out: list[tuple[int, int]] = []
    for t in steps:
        if out and t == out[-1][1] + 1:
            out[-1] = (out[-1][0], t)
        else:
            out.append((t, t))
    return out


def from_stlpy(spec: Any, outputs: Any = None, *, exact_robustness: bool = True,
               sampling_period: float = 1.0) -> Formula:
    """An stlpy 0.3.0 formula as a hierstl :class:`~hierstl.stl.Formula` (module docstring).

    Parameters
    ----------
    spec : stlpy.STL.STLFormula
        An ``STLTree``, ``LinearPredicate`` or ``NonlinearPredicate`` over signals y ∈ R^d.
    outputs : sequence of int, optional
        Keep only these components of stlpy's signal, in this order (e.g. ``(0, 1)``: the
        positions of stlpy's ``DoubleIntegrator(2)``, whose signal is y = [x; u] ∈ R⁶). Every
        predicate must then depend on these components only. Default: all d components.
    exact_robustness : bool
        True (default): ρ of the result equals stlpy's ``spec.robustness`` at every step.
        False: stlpy's circle predicates become Lipschitz-1 norm-ball atoms with the same
        Boolean semantics (for synthesis: φ^ε needs Lipschitz constants).
    sampling_period : float
        stlpy counts time in steps; hierstl intervals are in time units. Step t becomes time
        t·sampling_period (the system's dt: 1 for stlpy's double integrator, 0.1 for
        NonlinearReachAvoid's unicycle); evaluate the result with ``times = k·dt``.

    Returns
    -------
    Formula
        In PNF (stlpy formulas are negation-free); robustness over signals (T, len(outputs)).

    Raises
    ------
    StlpyConversionError
        Not an stlpy formula, bad ``outputs``, or a predicate reading a dropped component.
    """
    stl_mod = _stlpy()
    if not isinstance(spec, stl_mod.STLFormula):
        raise StlpyConversionError(
            f"from_stlpy: argument spec must be an stlpy STLFormula, got {type(spec).__name__}")
    d = int(spec.d)
    keep: tuple[int, ...] | None = None
    if outputs is not None:
        try:
            keep = tuple(int(i) for i in outputs)
        except (TypeError, ValueError):
            raise StlpyConversionError(
                f"from_stlpy: outputs must be a sequence of ints, got {outputs!r}") from None
        bad = [i for i in keep if not 0 <= i < d]
        if not keep or bad or len(set(keep)) != len(keep):
            raise StlpyConversionError(
                f"from_stlpy: outputs must be distinct indices in 0…{d - 1} (the signal has d = "
                f"{d} components), got {list(keep)}")
    try:
        dt = float(sampling_period)
    except (TypeError, ValueError):
        dt = math.nan
    if not (math.isfinite(dt) and dt > 0):
        raise StlpyConversionError(
            f"from_stlpy: sampling_period must be a finite number > 0, got {sampling_period!r}")
    return _Converter(keep, d, bool(exact_robustness), dt).convert(spec)
