"""Closed-form ball recursion of Example 4.1 (exact rational arithmetic).

For x⁺ = a·x + u + w with ‖u‖ ≤ ū and ‖w‖ ≤ w̄ (Euclidean balls in ℝⁿ, a > 0 scalar) the robust
controlled predecessor of a centred ball is again a centred ball:

    Pre(B_r) = {x : ∃u ∈ B_ū ∀w ∈ B_w̄ : a x + u + w ∈ B_r} = B_{(r − w̄ + ū)/a}   (r ≥ w̄),

and it is empty for r < w̄. For φ = G_[a_s, b_s] (R − ‖y‖ ≥ 0) with τ_k = k the tube of the
tTLT construction (reconstruction in ``docs/ttlt.md``) is, with r_{b_s} = R,

    r_s = min(R, pre(r_{s+1}))   for a_s ≤ s < b_s,        r_s = pre(r_{s+1})   for s < a_s,

and the satisfiable set is B_{r_0}. Every radius is returned as a :class:`fractions.Fraction`, so
the numbers are exact; this module is the oracle the general (polygonal) tree is checked against.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

__all__ = ["BallTube", "always_ball_tube", "ball_predecessor_radius"]

Number = int | float | Fraction | str


def _frac(value: Number, name: str) -> Fraction:
    try:
        out = Fraction(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a number, got {value!r}") from exc
    return out


def ball_predecessor_radius(r: Number, gain: Number, u_bar: Number, w_bar: Number = 0) -> Fraction:
    """Radius of Pre(B_r) for x⁺ = gain·x + u + w, ‖u‖ ≤ u_bar, ‖w‖ ≤ w_bar (exact).

    Parameters
    ----------
    r, gain, u_bar, w_bar
        Target radius, scalar state gain (> 0), input and disturbance bounds (≥ 0).

    Returns
    -------
    fractions.Fraction
        ``(r − w_bar + u_bar)/gain``.

    Raises
    ------
    ValueError
        If ``r < w_bar`` (the robust predecessor is empty) or an argument is out of range.
    """
    r, gain, u_bar, w_bar = (_frac(v, n) for v, n in
                             ((r, "r"), (gain, "gain"), (u_bar, "u_bar"), (w_bar, "w_bar")))
    if gain <= 0:
        raise ValueError(f"gain must be > 0, got {gain}")
    if u_bar < 0 or w_bar < 0:
        raise ValueError(f"u_bar and w_bar must be ≥ 0, got {u_bar}, {w_bar}")
    if r < w_bar:
        raise ValueError(f"Pre(B_r) is empty: r = {r} < w_bar = {w_bar}")
    return (r - w_bar + u_bar) / gain


@dataclass(frozen=True)
class BallTube:
    """Exact radii r_0 … r_b of the tube of G_[a,b] (R − ‖y‖ ≥ 0) (index = relative step).

    Parameters
    ----------
    radii : tuple of Fraction
        ``r_0 … r_b`` (exact; ``r_s < 0`` means empty).
    window : tuple of int
        ``(a, b)`` of the always operator.
    """

    radii: tuple[Fraction, ...]
    window: tuple[int, int]

    @property
    def satisfiable_radius(self) -> Fraction:
        """r_0: the satisfiable (initial) set is the closed ball of this radius."""
        return self.radii[0]

    def step_matching(self, radius: Number) -> int | None:
        """The relative step s with r_s == radius exactly, if any (to locate a paper value).

        Parameters
        ----------
        radius : int, str or Fraction
            The radius to find.

        Returns
        -------
        int or None
        """
        target = Fraction(radius)
        for s, r in enumerate(self.radii):
            if r == target:
                return s
        return None


def always_ball_tube(
    radius: Number, window: tuple[int, int], gain: Number, u_bar: Number, w_bar: Number = 0
) -> BallTube:
    """Exact tube of G_[a,b] (radius − ‖y‖ ≥ 0) for x⁺ = gain·x + u + w, y = x, τ_k = k.

    Parameters
    ----------
    radius
        R of the predicate (already tightened for φ^ε if wanted: R − ε).
    window
        (a, b) in steps, 0 ≤ a ≤ b.
    gain, u_bar, w_bar
        As in :func:`ball_predecessor_radius`.

    Returns
    -------
    BallTube
        Radii r_0 … r_b.
    """
    a, b = window
    if not (isinstance(a, int) and isinstance(b, int)) or a < 0 or b < a:
        raise ValueError(f"window must be integers 0 ≤ a ≤ b, got {window!r}")
    big_r = _frac(radius, "radius")
    if big_r < 0:
        raise ValueError(f"radius must be ≥ 0, got {big_r}")
    radii = [big_r]
    for s in range(b - 1, -1, -1):
        pre = ball_predecessor_radius(radii[-1], gain, u_bar, w_bar)
        radii.append(min(big_r, pre) if s >= a else pre)
    return BallTube(tuple(reversed(radii)), (a, b))
