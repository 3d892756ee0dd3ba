"""Euclidean balls ``B(c, r) = {x : ‖x − c‖ ≤ r}`` (Example 4.1: ‖u‖ ≤ 5.2, ‖w‖ ≤ 0.2, ‖y‖ ≤ 10).

Balls are exact through their support function ``h(d) = c·d + r‖d‖``, so ``P ⊖ B`` is exact for a
polytope ``P``. Minkowski sums with polytopes are not polytopes: use :meth:`Ball.inner_polytope`
(inscribed, flagged INNER) or :meth:`Ball.outer_polytope` (circumscribed, flagged OUTER), whose
Hausdorff distance to the ball is reported by :meth:`Ball.inner_error` / :meth:`Ball.outer_error`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._validation import as_float_array, as_matrix, as_vector, integer_at_least, readonly

from ._set_interface import directions_argument, interface_doc, points_argument
from .approximation import Approximation, combine, flip
from .polytope import Polytope
from .tolerance import ORTHOGONAL_RTOL, slack

__all__ = ["Ball"]


@dataclass(frozen=True, eq=False)
class Ball:
    """Closed Euclidean ball.

    Parameters
    ----------
    center
        Center, shape ``(n,)``.
    radius
        Radius ``r ≥ 0`` (finite).
    approximation
        Soundness flag (see :mod:`.approximation`).
    """

    center: np.ndarray
    radius: float
    approximation: Approximation = Approximation.EXACT

    def __post_init__(self) -> None:
        c = as_float_array(self.center, "Ball: center")
        if c.ndim != 1 or c.size == 0:
            raise ValueError(f"Ball: center must have shape (n,) with n >= 1, got shape {c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError(f"Ball: center must be a nonempty finite vector, got {self.center!r}")
        try:
            r = float(self.radius)
        except (TypeError, ValueError):
            raise TypeError(f"Ball: radius must be a number, got {self.radius!r}") from None
        if not np.isfinite(r) or r < 0:
            raise ValueError(f"Ball: radius must be finite and >= 0, got {r}")
        if not isinstance(self.approximation, Approximation):
            raise TypeError(
                f"Ball: approximation must be an Approximation, got {self.approximation!r}"
            )
        object.__setattr__(self, "center", readonly(c))
        object.__setattr__(self, "radius", r)

    @classmethod
    def origin(cls, dim: int, radius: float) -> Ball:
        """``B(0, radius)`` in ``ℝ^dim``.

        Parameters
        ----------
        dim : int
            The dimension.
        radius : float
            The radius (≥ 0).

        Returns
        -------
        Ball
            ``B(0, radius)``.
        """
        return cls(np.zeros(int(dim)), radius)

    @property
    def dim(self) -> int:
        """Ambient dimension."""
        return int(self.center.size)

    def __repr__(self) -> str:
        return (
            f"Ball(center={self.center.tolist()}, radius={self.radius:g}, "
            f"approximation={self.approximation.name})"
        )

    def is_empty(self) -> bool:
        """Balls are never empty."""
        return False

    def is_bounded(self) -> bool:
        """Balls are bounded."""
        return True

    @interface_doc("Ball", "``h(d) = c·d + r‖d‖`` (exact), batched over rows.")
    def support(self, directions: Any) -> np.ndarray | float:
        d = directions_argument(directions, "support: directions", self.dim)
        out = d @ self.center + self.radius * np.linalg.norm(d, axis=-1)
        return float(out) if d.ndim == 1 else out

    @interface_doc(
        "Ball", "Membership ``‖x − c‖ ≤ r`` (to ``slack(r)``), batched over leading dimensions."
    )
    def contains(self, points: Any) -> np.ndarray | bool:
        p = points_argument(points, "contains: points", self.dim)
        out = np.linalg.norm(p - self.center, axis=-1) <= self.radius + slack(self.radius)
        return bool(out) if p.ndim == 1 else out

    @interface_doc("Ball", "``B + t`` (exact).")
    def translate(self, t: Any) -> Ball:
        return Ball(
            self.center + as_vector(t, "translate: t", self.dim),
            self.radius,
            self.approximation,
        )

    @interface_doc("Ball", "``B(c₁,r₁) ⊕ B(c₂,r₂) = B(c₁+c₂, r₁+r₂)`` (exact).", other="Ball")
    def minkowski_sum(self, other: Ball) -> Ball:
        if not isinstance(other, Ball):
            raise TypeError("Ball.minkowski_sum: only Ball ⊕ Ball is a ball; approximate first")
        if other.dim != self.dim:
            raise ValueError(f"minkowski_sum: dimension mismatch, {self.dim} vs {other.dim}")
        return Ball(
            self.center + other.center,
            self.radius + other.radius,
            combine(self.approximation, other.approximation),
        )

    def pontryagin_difference(self, other: Ball) -> Ball | Polytope:
        """``B(c₁,r₁) ⊖ B(c₂,r₂) = B(c₁−c₂, r₁−r₂)``, empty polytope if ``r₂ > r₁`` (exact).

        Parameters
        ----------
        other : Ball
            The ball subtracted.

        Returns
        -------
        Ball or Polytope
            The difference (an empty polytope if ``r₂ > r₁``).
        """
        if not isinstance(other, Ball):
            raise TypeError("Ball.pontryagin_difference: only Ball ⊖ Ball is supported")
        if other.dim != self.dim:
            raise ValueError(
                f"pontryagin_difference: dimension mismatch, {self.dim} vs {other.dim}"
            )
        flag = combine(self.approximation, flip(other.approximation))
        r = self.radius - other.radius
        if r < -slack(self.radius):
            return Polytope.empty(self.dim, flag)
        return Ball(self.center - other.center, max(r, 0.0), flag)

    @interface_doc(
        "Ball",
        "Image under ``x ↦ M x + c`` when ``M = s·Q`` with ``Q`` orthogonal ``(n, n)`` (exact).",
        """
        Raises
        ------
        ValueError
            For other maps (the image is an ellipsoid, not a ball).
        """,
    )
    def affine_image(self, M: Any, c: Any = None) -> Ball:
        M = as_matrix(M, "affine_image: M", rows=self.dim, cols=self.dim)
        c = np.zeros(self.dim) if c is None else as_vector(c, "affine_image: c", self.dim)
        s = np.linalg.svd(M, compute_uv=False)
        if s[0] - s[-1] > ORTHOGONAL_RTOL * max(1.0, s[0]):
            raise ValueError(
                "affine_image: the image of a ball under a map that is not a scaled orthogonal "
                "matrix is an ellipsoid; approximate the ball by a polytope first"
            )
        return Ball(M @ self.center + c, float(s[0]) * self.radius, self.approximation)

    def volume(self) -> float:
        """Lebesgue volume ``π^{n/2} rⁿ / Γ(n/2 + 1)``."""
        from math import gamma, pi

        n = self.dim
        return pi ** (n / 2) * self.radius**n / gamma(n / 2 + 1)

    def bounding_box(self) -> Polytope:
        """The box ``c ± r`` (exact bounding box; keeps the flag)."""
        return Polytope.box(
            self.center - self.radius, self.center + self.radius, self.approximation
        )

    @interface_doc("Ball", "``n`` uniform samples (Gaussian direction, radius ``r·U^{1/n}``).")
    def sample(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        n = integer_at_least(n, "sample: n", 0)
        rng = np.random.default_rng(rng)
        g = rng.standard_normal((n, self.dim))
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        rad = self.radius * rng.uniform(size=(n, 1)) ** (1.0 / self.dim)
        return self.center + rad * g

    @interface_doc("Ball", "Euclidean projection on the ball (exact), batched.")
    def closest_point(self, points: Any) -> np.ndarray:
        p = points_argument(points, "closest_point: points", self.dim, finite=True)
        d = p - self.center
        nrm = np.linalg.norm(d, axis=-1, keepdims=True)
        f = np.where(nrm > self.radius, self.radius / np.where(nrm > 0, nrm, 1.0), 1.0)
        return self.center + f * d

    # -- polytopic approximations ---------------------------------------------------------------

    @staticmethod
    def inner_error(radius: float, n: int) -> float:
        """Hausdorff distance between ``B_r`` (2-D) and its inscribed regular ``n``-gon:
        ``r (1 − cos(π/n))``.

        Parameters
        ----------
        radius : float
            The radius r.
        n : int
            Number of sides.

        Returns
        -------
        float
            ``r (1 − cos(π/n))``.
        """
        return float(radius) * (1.0 - np.cos(np.pi / n))

    @staticmethod
    def outer_error(radius: float, n: int) -> float:
        """Hausdorff distance between ``B_r`` (2-D) and its circumscribed regular ``n``-gon:
        ``r (1/cos(π/n) − 1)``.

        Parameters
        ----------
        radius : float
            The radius r.
        n : int
            Number of sides.

        Returns
        -------
        float
            ``r (1/cos(π/n) − 1)``.
        """
        return float(radius) * (1.0 / np.cos(np.pi / n) - 1.0)

    def _normals(self, n: int) -> np.ndarray:
        """Unit directions: angles ``2πk/n`` in 2-D; ``±eᵢ`` and ``n − 2d`` fixed pseudo-random
        ones in ≥ 3-D."""
        d = self.dim
        if d == 2:
            t = 2 * np.pi * np.arange(n) / n
            return np.column_stack((np.cos(t), np.sin(t)))
        base = np.vstack((np.eye(d), -np.eye(d)))
        extra = max(0, n - 2 * d)
        if extra:
            g = np.random.default_rng(12345).standard_normal((extra, d))
            base = np.vstack((base, g / np.linalg.norm(g, axis=1, keepdims=True)))
        return base

    def inner_polytope(self, n: int = 64) -> Polytope:
        """Inscribed polytope (flag INNER): regular ``n``-gon in 2-D with a vertex at angle 0.

        Its Hausdorff distance to the ball is :meth:`inner_error` (2-D). In 1-D the interval is
        exact. In ≥ 3-D: hull of ``±eᵢ`` and ``n − 2d`` fixed pseudo-random unit directions
        (the error is then computed by :meth:`polytope_error`).

        Parameters
        ----------
        n : int
            Number of vertices (2-D) or directions (n-D).

        Returns
        -------
        Polytope
            Inscribed polytope, flag INNER.
        """
        n = self._check_n(n)
        if self.dim == 1:
            return self.bounding_box()  # the interval itself: exact
        flag = combine(self.approximation, Approximation.INNER)
        return Polytope.from_vertices(self.center + self.radius * self._normals(n), flag)

    def outer_polytope(self, n: int = 64) -> Polytope:
        """Circumscribed polytope (flag OUTER): ``n`` tangent facets with normals at angles
        ``2πk/n`` in 2-D (error :meth:`outer_error`); in ≥ 3-D tangent facets with the directions
        of :meth:`inner_polytope`.

        Parameters
        ----------
        n : int
            Number of facets.

        Returns
        -------
        Polytope
            Circumscribed polytope, flag OUTER.
        """
        n = self._check_n(n)
        if self.dim == 1:
            return self.bounding_box()  # the interval itself: exact
        N = self._normals(n)
        return Polytope(N, N @ self.center + self.radius, combine(self.approximation,
                                                                 Approximation.OUTER))

    def polytope_error(self, P: Polytope) -> float:
        """Hausdorff distance between the ball and a polytope that is inscribed in it
        (``r − min facet distance``) or circumscribed (``max vertex distance − r``), computed.

        Parameters
        ----------
        P : Polytope
            A polytope inscribed in or circumscribing the ball.

        Returns
        -------
        float
            The Hausdorff distance.
        """
        V = P.vertices()
        dv = np.linalg.norm(V - self.center, axis=1)
        if np.all(dv <= self.radius + slack(self.radius)):
            Pr = P.remove_redundancy()
            return float(self.radius - np.min(Pr.b - Pr.A @ self.center))
        return float(dv.max() - self.radius)

    def _check_n(self, n: int) -> int:
        n = integer_at_least(n, "polytope approximation of a ball: n", 0)
        if n < max(3, 2 * self.dim):
            raise ValueError(f"polytope approximation of a ball needs n >= {max(3, 2 * self.dim)}")
        return n

    @interface_doc(
        "Ball",
        "Draw a 2-D ball as a circle patch (matplotlib imported lazily).",
        """
        Returns
        -------
        matplotlib.patches.Circle
            The patch.
        """,
    )
    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        from .drawing import plot_ball

        return plot_ball(self, ax, **kwargs)
