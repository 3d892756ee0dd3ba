"""Boolean (Definition 2.1) and robust (Definition 2.2) semantics on sampled, finite traces.

Sampling
--------
Sample k is taken at time τ_k (``times``; default τ_k = k). Intervals are in time units and
select the samples Ω(τ_k + a, τ_k + b) = {k′ : τ_k + a ≤ τ_k′ ≤ τ_k + b} (τ_k′ < τ_k + b for
``[a, b)``). Endpoints are matched with an absolute tolerance ``tol`` (:func:`time_tolerance`,
about 1e-9 of the smallest sampling step): a sample within ``tol`` of τ_k + a or of a closed
right end counts as inside, one within ``tol`` of an open right end as outside. This only
absorbs floating-point rounding of τ_k + a (e.g. τ = 0.1·k); it never moves a sample that is
genuinely (by more than ``tol``) on one side.

Finite traces
-------------
Windows that run past the last sample see only the existing samples. Hence F_I over a window
with no sample is −∞ (false) and G_I over it is +∞ (true); until needs its φ₂-sample k′ to
exist. Nothing is padded in the caller's data and inputs are never modified. Use
``formula.horizon`` to check that a trace is long enough: ρ^φ(y, k) equals the value on any
longer trace iff τ_{T−1} ≥ τ_k + horizon (up to ``tol``).

Until (paper convention)
------------------------
ρ^{φ₁ U_I φ₂}(k) = max_{k′∈Ω(τ_k+a, τ_k+b)} min{ρ^{φ₂}(k′), min_{k″∈Ω(τ_k, τ_k′)} ρ^{φ₁}(k″)}:
φ₁ is required on the *closed* range, k′ included (rtamt excludes k′; the paper's φ₁ U φ₂
equals rtamt's ``φ₁ until (φ₂ and φ₁)``).

Boolean versus robust semantics
-------------------------------
:func:`satisfied` is computed with Boolean operations (atoms: v ≥ 0, or v > 0 for strict
atoms; ∧/∨/F/G/U as and/or/any/all), never by thresholding ρ. The two agree wherever ρ ≠ 0:
ρ > 0 ⇒ satisfied, ρ < 0 ⇒ not satisfied. At ρ = 0 either can happen (e.g. ``y1 < 3`` at
y1 = 3 has ρ = 0 and is false; ``y1 <= 3`` there is true). The paper's "y ⊨ φ iff
ρ^φ(y, 0) ≥ 0" holds for non-strict atoms.

Complexity (T samples, B trajectories, all vectorized over B and time)
---------------------------------------------------------------------
* atoms, ∧, ∨: O(B·T) per node;
* F/G with uniform sampling: van Herk/Gil-Werman running min/max, O(B·T) independent of the
  window length; unbounded windows: one reversed accumulate, O(B·T);
* F/G with non-uniform sampling: window index ranges by ``np.searchsorted`` and a sparse table,
  O(B·T·log W) for windows of at most W samples (O(B·T) for unbounded windows);
* U/R bounded, uniform sampling: a Gil-Werman-style block decomposition of the until
  (:func:`_until_blocks`), O(B·T) independent of the window length; non-uniform sampling:
  O(B·T·W); unbounded: an associative (doubling) scan of the clamp maps
  x ↦ max(c, min(d, x)), O(B·T·log T).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._memo import IdentityMemo
from hierstl.errors import ArgumentError, ArgumentTypeError

from . import syntax

__all__ = ["robustness", "satisfied", "time_tolerance", "window_indices"]


# -- input validation -------------------------------------------------------------------------
def _as_signal(signal: Any) -> tuple[np.ndarray, bool]:
    """Return (y of shape (B, T, n_y), batched?)."""
    if isinstance(signal, np.ndarray) and signal.dtype == object:
        raise ArgumentError("signal must be a real numeric array, got dtype object")
    try:
        y = np.asarray(signal)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"signal must be a real numeric array: {exc}") from exc
    if y.dtype.kind not in "biuf":
        raise ArgumentError(f"signal must be a real numeric array, got dtype {y.dtype}")
    y = y.astype(float, copy=False)
    if y.ndim == 1:
        y3, batched = y[None, :, None], False
    elif y.ndim == 2:
        y3, batched = y[None], False
    elif y.ndim == 3:
        y3, batched = y, True
    else:
        raise ArgumentError(
            f"signal must have shape (T,), (T, n_y) or (B, T, n_y), got shape {y.shape}"
        )
    if y3.shape[1] == 0:
        raise ArgumentError("signal has no samples (T = 0)")
    if y3.shape[2] == 0:
        raise ArgumentError("signal has no output components (n_y = 0)")
    finite = np.isfinite(y3)
    if not finite.all():
        b, k, i = (int(v) for v in np.argwhere(~finite)[0])
        where = f"trajectory {b}, " if batched else ""
        raise ArgumentError(
            f"signal has a non-finite value {y3[b, k, i]} at {where}time step {k}, component "
            f"y{i + 1}"
        )
    return y3, batched


def _as_times(times: Any, T: int) -> np.ndarray | None:
    if times is None:
        return None
    try:
        t = np.asarray(times, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"times must be a real 1-D array: {exc}") from exc
    if t.shape != (T,):
        raise ArgumentError(f"times must have shape ({T},) to match the signal, got {t.shape}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ArgumentError(f"times has a non-finite value {t[bad[0]]} at time step {bad[0]}")
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        k = int(bad[0])
        raise ArgumentError(
            f"times must be strictly increasing: times[{k}] = {t[k]} >= times[{k + 1}] = {t[k + 1]}"
        )
    return t


def time_tolerance(times: np.ndarray | None, T: int | None = None) -> float:
    """Absolute tolerance used to match interval endpoints against sample times.

    ``tol = min(1e-3·Δ, max(1e-9·Δ, 1e-13·max|τ|))`` with Δ the smallest sampling step
    (Δ = 1 and τ_k = k for ``times=None``, which then needs ``T``).

    Parameters
    ----------
    times : numpy.ndarray or None
        Sample times (``None``: τ_k = k).
    T : int, optional
        Trace length, needed when ``times`` is ``None``.

    Returns
    -------
    float
        The tolerance.
    """
    if times is None:
        dmin, scale = 1.0, float(max((T or 1) - 1, 0))
    else:
        t = np.asarray(times, dtype=float)
        dmin = float(np.min(np.diff(t))) if t.size > 1 else max(1.0, abs(float(t[0])))
        scale = float(max(abs(t[0]), abs(t[-1])))
    return min(1e-3 * dmin, max(1e-9 * dmin, 1e-13 * scale))


# -- windows ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Offset:
    """Window [k + lo, k + hi) ∩ [0, T) for every k (hi = None: unbounded)."""

    lo: int
    hi: int | None


@dataclass(frozen=True)
class _Ranges:
    """Window [lo[k], hi[k]) for every k (hi exclusive; empty if hi ≤ lo)."""

    lo: np.ndarray
    hi: np.ndarray


def _window(interval: syntax.Interval, times: np.ndarray | None, T: int, tol: float):
    a, b = interval.a, interval.b
    if times is None:
        # offsets clipped to the trace: a window reaching past the last sample from every k
        # (hi ≥ T) is the unbounded one, so nothing is ever sized by the window
        lo = min(max(math.ceil(a - tol), 0), T)
        if not interval.bounded:
            return _Offset(lo, None)
        last = math.floor(b + tol) + 1 if interval.right_closed else math.ceil(b - tol)
        if last >= T:
            return _Offset(lo, None)
        return _Offset(lo, max(last, lo))
    lo = np.searchsorted(times, times + (a - tol), side="left")
    if interval.bounded:
        if interval.right_closed:
            hi = np.searchsorted(times, times + (b + tol), side="right")
        else:
            hi = np.searchsorted(times, times + (b - tol), side="left")
        hi = np.maximum(hi, lo)
    else:
        hi = np.full(T, T)
    k = np.arange(T)
    dlo = int(lo[0])
    if np.array_equal(lo, np.minimum(k + dlo, T)):
        if not interval.bounded:
            return _Offset(dlo, None)
        dhi = int(hi[0])
        if np.array_equal(hi, np.minimum(k + dhi, T)):
            return _Offset(dlo, dhi)
    return _Ranges(lo, hi)


def window_indices(interval: syntax.Interval, times: Any = None, T: int | None = None):
    """Index ranges of Ω(τ_k + a, τ_k + b): arrays ``(lo, hi)`` with the window of sample k
    being ``lo[k] <= k' < hi[k]`` (empty if ``hi[k] <= lo[k]``).

    Give ``times`` (strictly increasing) or, for τ_k = k, the trace length ``T``.

    Parameters
    ----------
    interval : Interval
        The interval [a, b] of the temporal operator.
    times : array_like, optional
        Strictly increasing sample times.
    T : int, optional
        Trace length, for τ_k = k.

    Returns
    -------
    tuple of numpy.ndarray
        ``(lo, hi)``, each of length T.
    """
    if times is None:
        if T is None:
            raise ArgumentError("window_indices: give times or the trace length T")
        if isinstance(T, bool) or not isinstance(T, int | np.integer) or T < 1:
            raise ArgumentError(f"window_indices: T must be a positive integer, got {T!r}")
        T = int(T)
        t = None
    else:
        if np.ndim(times) != 1:
            raise ArgumentError(f"times must be a 1-D array, got shape {np.shape(times)}")
        T = len(times)
        t = _as_times(times, T)
    win = _window(interval, t, T, time_tolerance(t, T))
    return _bounds(win, T)


def _bounds(win, T: int) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(win, _Ranges):
        return win.lo, win.hi
    k = np.arange(T)
    lo = np.minimum(k + win.lo, T)
    hi = np.full(T, T) if win.hi is None else np.minimum(k + win.hi, T)
    return lo, hi


# -- windowed reductions ----------------------------------------------------------------------
def _shift(m: np.ndarray, s: int, ident) -> np.ndarray:
    """out[:, k] = m[:, k + s] (identity past the end)."""
    if s == 0:
        return m
    T = m.shape[1]
    out = np.full_like(m, ident)
    if s < T:
        out[:, : T - s] = m[:, s:]
    return out


def _suffix(x: np.ndarray, op) -> np.ndarray:
    return op.accumulate(x[:, ::-1], axis=1)[:, ::-1]


def _sliding(x: np.ndarray, w: int, op, ident) -> np.ndarray:
    """van Herk/Gil-Werman: out[:, j] = op over x[:, j : j + w] (truncated at T), O(T).

    The trace (padded with the identity) is cut into blocks of w samples; with g the running
    op from each block's start and h the one from its end, out[j] = op(h[j], g[j + w − 1]).
    """
    B, T = x.shape
    if w == 1:
        return x
    nb = -(-T // w) + 1
    P = nb * w
    xp = np.full((B, P), ident, dtype=x.dtype)
    xp[:, :T] = x
    if 100 * w > B * T:  # few samples per in-block step: numpy's accumulate is cheaper
        blocks = xp.reshape(B, nb, w)
        g = op.accumulate(blocks, axis=2).reshape(B, P)
        h = op.accumulate(blocks[:, :, ::-1], axis=2)[:, :, ::-1].reshape(B, P)
        return op(h[:, :T], g[:, w - 1 : w - 1 + T])
    # in-block position first: each step is one vectorized op over all blocks and trajectories
    bt = np.ascontiguousarray(xp.reshape(B, nb, w).transpose(2, 0, 1))  # (w, B, nb)
    g = np.empty_like(bt)
    h = np.empty_like(bt)
    g[0] = bt[0]
    h[w - 1] = bt[w - 1]
    for i in range(1, w):
        op(g[i - 1], bt[i], out=g[i])
        op(h[w - i], bt[w - 1 - i], out=h[w - 1 - i])
    out = np.empty((w, B, nb - 1), dtype=x.dtype)
    out[0] = h[0, :, : nb - 1]
    op(h[1:, :, : nb - 1], g[: w - 1, :, 1:], out=out[1:])
    return out.transpose(1, 2, 0).reshape(B, (nb - 1) * w)[:, :T]


def _gather(m: np.ndarray, idx: np.ndarray, ident) -> np.ndarray:
    """out[:, k] = m[:, idx[k]] (identity where idx[k] >= T)."""
    T = m.shape[1]
    inside = idx < T
    out = m[:, np.minimum(idx, T - 1)]
    if not inside.all():
        out[:, ~inside] = ident
    return out


def _range_reduce(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, op, ident) -> np.ndarray:
    """op over x[:, lo[k]:hi[k]] for every k via a sparse table, O(T log W)."""
    B, T = x.shape
    width = hi - lo
    out = np.full((B, T), ident, dtype=x.dtype)
    nonempty = np.flatnonzero(width > 0)
    if nonempty.size == 0:
        return out
    levels = int(width.max()).bit_length()
    table = [x]
    for i in range(1, levels):
        s = 1 << (i - 1)
        prev = table[-1]
        cur = prev.copy()
        cur[:, : T - s] = op(prev[:, : T - s], prev[:, s:])
        table.append(cur)
    st = np.stack(table)
    w = width[nonempty]
    lvl = np.frexp(w.astype(float))[1].astype(np.intp) - 1
    l_idx = lo[nonempty]
    r_idx = hi[nonempty] - (np.left_shift(1, lvl))
    out[:, nonempty] = op(st[lvl, :, l_idx], st[lvl, :, r_idx]).T
    return out


def _reduce(x: np.ndarray, win, op, ident) -> np.ndarray:
    B, T = x.shape
    if isinstance(win, _Offset):
        if win.hi is None:
            return _shift(_suffix(x, op), win.lo, ident)
        w = win.hi - win.lo
        if w <= 0:
            return np.full_like(x, ident)
        return _shift(_sliding(x, w, op, ident), win.lo, ident)
    if np.all(win.hi == T):
        return _gather(_suffix(x, op), win.lo, ident)
    return _range_reduce(x, win.lo, win.hi, op, ident)


def _clamp_suffix(r1: np.ndarray, r2: np.ndarray, top, bottom) -> np.ndarray:
    """X(j) = max_{k'≥j} min(r2(k'), min_{j≤k''≤k'} r1(k'')) by a doubling scan of the maps
    f_j(x) = max(c_j, min(d_j, x)), c_j = min(r1_j, r2_j), d_j = r1_j (closed under ∘)."""
    T = r1.shape[1]
    c = np.minimum(r1, r2)
    d = r1.copy()
    s = 1
    while s < T:
        c_new = c.copy()
        c_new[:, : T - s] = np.maximum(c[:, : T - s], np.minimum(d[:, : T - s], c[:, s:]))
        d_new = d.copy()
        d_new[:, : T - s] = np.minimum(d[:, : T - s], d[:, s:])
        c, d = c_new, d_new
        s *= 2
    return c


def _until_blocks(r1: np.ndarray, r2: np.ndarray, w: int, top, bottom) -> np.ndarray:
    """Fixed-width until core in O(T): out[:, j] = max_{k'∈[j, j+w)} min(r2(k'), min r1[j..k']).

    Gil-Werman for until: cut the (identity-padded) trace into blocks of w samples. A window
    [j, j+w) is the tail of j's block plus the head of the next one, so
    out[j] = max(X[j], min(S[j], P[j + w − 1])) with, inside each block, X the until from j to
    the block end (backward recursion X[j] = max(min(r2, r1)[j], min(r1[j], X[j+1]))), S the
    suffix min of r1 and P the until from the block start (forward running max).
    """
    B, T = r1.shape
    nb = -(-T // w) + 1
    P = nb * w

    def blocks(x, fill):
        xp = np.full((B, P), fill, dtype=x.dtype)
        xp[:, :T] = x
        return np.ascontiguousarray(xp.reshape(B, nb, w).transpose(2, 0, 1))  # (w, B, nb)

    a1, a2 = blocks(r1, top), blocks(r2, bottom)
    both = np.minimum(a1, a2)
    run1 = a1.copy()  # prefix min of r1 in the block
    fwd = both.copy()  # P
    suf1 = a1.copy()  # S
    bwd = both.copy()  # X
    for i in range(1, w):
        np.minimum(run1[i - 1], a1[i], out=run1[i])
        np.maximum(fwd[i - 1], np.minimum(a2[i], run1[i]), out=fwd[i])
        b = w - 1 - i
        np.minimum(a1[b], suf1[b + 1], out=suf1[b])
        np.maximum(both[b], np.minimum(a1[b], bwd[b + 1]), out=bwd[b])
    out = np.empty((w, B, nb - 1), dtype=r1.dtype)
    out[0] = bwd[0, :, : nb - 1]  # window = exactly one block
    np.maximum(
        bwd[1:, :, : nb - 1],
        np.minimum(suf1[1:, :, : nb - 1], fwd[: w - 1, :, 1:]),
        out=out[1:],
    )
    return out.transpose(1, 2, 0).reshape(B, (nb - 1) * w)[:, :T]


def _until(r1: np.ndarray, r2: np.ndarray, win, top, bottom) -> np.ndarray:
    """Paper until: max over k' in the window of min(r2(k'), min over [k, k'] of r1)."""
    B, T = r1.shape
    lo, hi = _bounds(win, T)
    # min of r1 over [k, lo_k): the part of [k, k'] before the window opens
    if isinstance(win, _Offset):
        before = _reduce(r1, _Offset(0, win.lo), np.minimum, top)
    else:
        before = _range_reduce(r1, np.arange(T), lo, np.minimum, top)
    unbounded = (isinstance(win, _Offset) and win.hi is None) or np.all(hi == T)
    if unbounded:
        inside = _gather(_clamp_suffix(r1, r2, top, bottom), lo, bottom)
    elif isinstance(win, _Offset) and win.hi is not None:  # hi None: unbounded above
        w = win.hi - win.lo
        if w <= 0:
            return np.full((B, T), bottom, dtype=r1.dtype)
        inside = _shift(_until_blocks(r1, r2, w, top, bottom), win.lo, bottom)
    else:  # non-uniform sampling: O(T·W) over the offsets inside the window
        width = hi - lo
        inside = np.full((B, T), bottom, dtype=r1.dtype)
        running = np.full((B, T), top, dtype=r1.dtype)
        for d in range(int(width.max())):
            valid = d < width
            idx = np.minimum(lo + d, T - 1)
            running = np.minimum(running, r1[:, idx])
            inside = np.where(valid, np.maximum(inside, np.minimum(r2[:, idx], running)), inside)
    return np.minimum(before, inside)


# -- evaluation -------------------------------------------------------------------------------
class _Evaluator:
    def __init__(self, y: np.ndarray, times: np.ndarray | None, boolean: bool) -> None:
        self.y = y
        self.B, self.T = y.shape[0], y.shape[1]
        self.times = times
        self.tol = time_tolerance(times, self.T)
        self.boolean = boolean
        self.top = True if boolean else math.inf
        self.bottom = False if boolean else -math.inf
        self.dtype = bool if boolean else float
        self.windows: dict[syntax.Interval, Any] = {}
        self.cache: IdentityMemo[syntax.Formula, np.ndarray] = IdentityMemo()

    def window(self, interval: syntax.Interval):
        win = self.windows.get(interval)
        if win is None:
            win = _window(interval, self.times, self.T, self.tol)
            self.windows[interval] = win
        return win

    def neg(self, x: np.ndarray) -> np.ndarray:
        return np.logical_not(x) if self.boolean else -x

    def eval(self, f: syntax.Formula) -> np.ndarray:
        return self.cache.get(f, self._eval)

    def _eval(self, f: syntax.Formula) -> np.ndarray:
        shape = (self.B, self.T)
        if isinstance(f, syntax.TrueFormula):
            return np.full(shape, self.top, dtype=self.dtype)
        if isinstance(f, syntax.FalseFormula):
            return np.full(shape, self.bottom, dtype=self.dtype)
        if isinstance(f, syntax.Atom):
            try:
                v = np.asarray(f.value(self.y), dtype=float)
            except ValueError as exc:
                raise ArgumentError(f"atom {f}: {exc}") from exc
            if v.shape != shape:
                raise ArgumentError(
                    f"atom {f}: predicate returned shape {v.shape}, expected {shape}"
                )
            if self.boolean:
                return v > 0 if f.strict else v >= 0
            return v
        if isinstance(f, syntax.Not):
            return self.neg(self.eval(f.child))
        if isinstance(f, syntax.And):
            return _fold(np.minimum, [self.eval(c) for c in f.children])
        if isinstance(f, syntax.Or):
            return _fold(np.maximum, [self.eval(c) for c in f.children])
        if isinstance(f, syntax.Eventually):
            return _reduce(self.eval(f.child), self.window(f.interval), np.maximum, self.bottom)
        if isinstance(f, syntax.Always):
            return _reduce(self.eval(f.child), self.window(f.interval), np.minimum, self.top)
        if isinstance(f, syntax.Until):
            r1, r2 = self.eval(f.left), self.eval(f.right)
            return _until(r1, r2, self.window(f.interval), self.top, self.bottom)
        if isinstance(f, syntax.Release):
            r1, r2 = self.neg(self.eval(f.left)), self.neg(self.eval(f.right))
            return self.neg(_until(r1, r2, self.window(f.interval), self.top, self.bottom))
        raise ArgumentTypeError(f"unknown formula node {type(f).__name__}")


def _fold(op, arrays: list[np.ndarray]) -> np.ndarray:
    out = op(arrays[0], arrays[1])
    for arr in arrays[2:]:
        op(out, arr, out=out)
    return out


def _run(formula: syntax.Formula, signal: Any, times: Any, boolean: bool) -> np.ndarray:
    if not isinstance(formula, syntax.Formula):
        raise ArgumentTypeError(f"expected a Formula, got {type(formula).__name__}")
    y, batched = _as_signal(signal)
    t = _as_times(times, y.shape[1])
    n_y = y.shape[2]
    for atom in formula.atoms():
        try:
            atom.function.check_dimension(n_y)
        except ValueError as exc:
            raise ArgumentError(f"atom {atom}: {exc}") from exc
    out = _Evaluator(y, t, boolean).eval(formula)
    out = np.array(out, dtype=bool if boolean else float, copy=True)
    return out if batched else out[0]


@syntax.trace_documented
def robustness(formula: syntax.Formula, signal: Any, times: Any = None) -> np.ndarray:
    """Robustness ρ^φ(y, k) of Definition 2.2 at every sample k.

    Parameters
    ----------
    formula : Formula
        Any formula (PNF or with ``Not``).
    {trace}

    Returns
    -------
    numpy.ndarray
        Shape ``(T,)`` (``(B, T)`` for a batch); entries may be ±∞ (see the module docstring).

    Raises
    ------
    ValueError
        Bad signal or times, or an atom that cannot be evaluated on the signal.
    """
    return _run(formula, signal, times, boolean=False)


@syntax.trace_documented
def satisfied(formula: syntax.Formula, signal: Any, times: Any = None) -> np.ndarray:
    """Boolean semantics (y, k) ⊨ φ of Definition 2.1 at every k, by Boolean operations.

    Parameters
    ----------
    formula : Formula
        Any formula (PNF or with ``Not``); an atom holds where v ≥ 0 (v > 0 if ``strict``).
    {trace}

    Returns
    -------
    numpy.ndarray
        ``bool``, shape ``(T,)`` (``(B, T)`` for a batch).

    Raises
    ------
    ValueError
        As :func:`robustness`.
    """
    return _run(formula, signal, times, boolean=True)
