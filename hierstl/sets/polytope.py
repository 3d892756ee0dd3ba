"""Convex polyhedra in H-representation ``{x : A x ≤ b}`` with V-representation on demand.

Rows are normalized to unit Euclidean norm on construction (see :mod:`.tolerance`), so offsets
and slacks are distances. In dimension 2 every operation has a closed form (vertex enumeration
by clipping each constraint line, Minkowski sum by merging edge normals, projection of points on
edges) and no optimization problem is solved; in dimensions ≥ 3 we use HiGHS linear programs and
qhull. The numeric kernels on arrays live in :mod:`hierstl.sets._representation`.

Polyhedra may be unbounded (half-spaces, cylinders from singular preimages); methods that need a
bounded set (``vertices``, ``volume``, ``sample``, ``plot``) say so with a ``ValueError``.
Lower-dimensional ("flat") sets are represented with pairs of opposite rows and handled by
reducing to their affine hull.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from . import _lp, _planar
from . import _representation as rep
from ._checks import as_float_array, check_count, check_matrix, check_vector, points_arg, readonly
from .approximation import Approximation, combine, flip
from .memory import SetTooLargeError, chunk_rows, guard_entries
from .tolerance import ATOL, LP_TOL, slack

if TYPE_CHECKING:
    from .ball import Ball
    from .union import PolytopeUnion

__all__ = ["Polytope", "SetTooLargeError", "convex_hull"]

# the set layer's predecessor (sets.reach) still imports these under their old names
_check_count, _check_matrix, _check_vector = check_count, check_matrix, check_vector

# ----------------------------------------------------------------------------------------------
# the value type
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Polytope:
    """A convex polyhedron ``{x ∈ ℝⁿ : A x ≤ b}``, usually bounded (a polytope).

    Parameters
    ----------
    A
        Constraint normals, shape ``(m, n)``; ``m = 0`` is the whole space ``ℝⁿ``. Rows are
        normalized to unit norm; zero rows ``0 ≤ b_i`` are dropped (or make the set empty).
    b
        Offsets, shape ``(m,)``. ``+inf`` drops the row, ``-inf`` makes the set empty.
    approximation
        How this set relates to the set it stands for (:class:`Approximation`).

    Notes
    -----
    ``==`` is identity; use :meth:`equals` for set equality. Arrays are read-only. Every
    set-valued method returns a new object whose ``approximation`` follows the rules of
    :mod:`.approximation`; exact algorithms keep the operands' flags.
    """

    A: np.ndarray
    b: np.ndarray
    approximation: Approximation = Approximation.EXACT

    def __post_init__(self) -> None:
        A = as_float_array(self.A, "Polytope: A")
        b = as_float_array(self.b, "Polytope: b")
        if A.ndim != 2 or A.shape[1] == 0:
            raise ValueError(f"Polytope: A must have shape (m, n) with n >= 1, got {A.shape}")
        if b.shape != (A.shape[0],):
            raise ValueError(
                f"Polytope: b must have shape ({A.shape[0]},) to match A {A.shape}, got {b.shape}"
            )
        if not np.all(np.isfinite(A)):
            i = int(np.argwhere(~np.isfinite(A))[0][0])
            raise ValueError(f"Polytope: A has a non-finite entry in row {i}")
        if np.any(np.isnan(b)):
            raise ValueError(f"Polytope: b is NaN at index {int(np.flatnonzero(np.isnan(b))[0])}")
        if not isinstance(self.approximation, Approximation):
            raise TypeError(
                f"Polytope: approximation must be an Approximation, got {self.approximation!r}"
            )
        A, b, empty = rep.normalize(A, b)
        object.__setattr__(self, "A", readonly(A))
        object.__setattr__(self, "b", readonly(b))
        object.__setattr__(self, "_cache", {"empty": True} if empty else {})

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def _raw(
        cls,
        A: np.ndarray,
        b: np.ndarray,
        approximation: Approximation = Approximation.EXACT,
        vertices: np.ndarray | None = None,
        **cache: Any,
    ) -> Polytope:
        """Internal constructor for rows that are already unit-normalized (no copying)."""
        obj = object.__new__(cls)
        object.__setattr__(obj, "A", readonly(A))
        object.__setattr__(obj, "b", readonly(b))
        object.__setattr__(obj, "approximation", approximation)
        c: dict[str, Any] = dict(cache)
        if vertices is not None:
            c["vertices"] = readonly(vertices)
            c["empty"] = len(vertices) == 0
            c["bounded"] = True
        object.__setattr__(obj, "_cache", c)
        return obj

    @classmethod
    def from_normalized(
        cls,
        A: Any,
        b: Any,
        approximation: Approximation = Approximation.EXACT,
        vertices: Any = None,
        *,
        check: bool = True,
    ) -> Polytope:
        """Trusted constructor for an H-representation whose rows are already unit-normalized.

        Unlike ``Polytope(A, b)`` it neither re-normalizes nor drops rows (no zero rows, no
        infinite offsets are expected), and it can take the set's vertices, which are then
        cached as its V-representation (so :meth:`vertices` does not enumerate them again).
        Use it for rows produced by an exact computation that normalizes them (e.g. a closed-form
        planar engine); anything else should go through ``Polytope(A, b)``.

        Parameters
        ----------
        A
            Unit-norm rows, shape ``(m, n)`` with ``n >= 1``.
        b
            Finite offsets, shape ``(m,)``.
        approximation
            Soundness flag of the set (:class:`Approximation`); kept as given.
        vertices
            Optional vertices, shape ``(k, n)``; they must be exactly the vertices of
            ``{A x ≤ b}`` (``k = 0`` declares the set empty, ``k >= 1`` declares it bounded).
            **Not verified** (that would cost a vertex enumeration): a wrong array gives wrong
            answers from every method that uses the V-representation.
        check
            When ``True`` (default), cheap ``O(m n)`` checks run: shapes, finiteness, and unit
            row norms (``| ‖a_i‖ − 1 | ≤ 1e-9``); each failure is a ``ValueError`` naming the
            argument and row. ``False`` skips them (for hot loops whose rows are unit by
            construction); the shapes of ``A``, ``b`` and ``vertices`` are still checked.

        Returns
        -------
        Polytope
            Owning read-only copies of the arrays (the caller's arrays are not frozen).
        """
        A = np.array(A, dtype=float)
        b = np.array(b, dtype=float)
        if A.ndim != 2 or A.shape[1] == 0:
            raise ValueError(
                f"Polytope.from_normalized: A must have shape (m, n) with n >= 1, got {A.shape}"
            )
        m, n = A.shape
        if b.shape != (m,):
            raise ValueError(
                f"Polytope.from_normalized: b must have shape ({m},) to match A {A.shape}, "
                f"got {b.shape}"
            )
        V = None
        if vertices is not None:
            V = np.array(vertices, dtype=float)
            if V.ndim != 2 or V.shape[1] != n:
                raise ValueError(
                    f"Polytope.from_normalized: vertices must have shape (k, {n}), got {V.shape}"
                )
        if not isinstance(approximation, Approximation):
            raise TypeError(
                "Polytope.from_normalized: approximation must be an Approximation, "
                f"got {approximation!r}"
            )
        if check:
            for name, arr in (("A", A), ("b", b), ("vertices", V)):
                if arr is not None and not np.all(np.isfinite(arr)):
                    pos = np.argwhere(~np.isfinite(arr))[0]
                    where = f"row {int(pos[0])}" if arr.ndim == 2 else f"index {int(pos[0])}"
                    raise ValueError(
                        f"Polytope.from_normalized: {name} has a non-finite entry in {where}"
                    )
            dev = np.abs(np.linalg.norm(A, axis=1) - 1.0)
            if m and dev.max() > 1e-9:
                i = int(np.argmax(dev))
                raise ValueError(
                    f"Polytope.from_normalized: row {i} of A has norm "
                    f"{np.linalg.norm(A[i]):.12g}, not 1; use Polytope(A, b) to normalize"
                )
        return cls._raw(A, b, approximation, V)

    @classmethod
    def _from_rows(cls, A, b, approximation=Approximation.EXACT, vertices=None) -> Polytope:
        A, b, empty = rep.normalize(np.asarray(A, float), np.asarray(b, float))
        if empty:
            return cls.empty(A.shape[1], approximation)
        return cls._raw(A, b, approximation, vertices)

    @classmethod
    def box(cls, lo: Any, hi: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The box ``{x : lo ≤ x ≤ hi}`` (infinite bounds allowed; ``lo ≤ hi`` required).

        Parameters
        ----------
        lo, hi : array_like
            Lower and upper bounds ``(n,)`` (infinite entries allowed).
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            The box.

        Raises
        ------
        ValueError
            Shapes differ, a bound is NaN, or ``lo > hi`` somewhere.
        """
        lo = as_float_array(lo, "box: lo").reshape(-1)
        hi = as_float_array(hi, "box: hi").reshape(-1)
        if lo.shape != hi.shape or lo.size == 0:
            raise ValueError(
                f"box: lo and hi must be equal-length vectors, got {lo.shape}, {hi.shape}"
            )
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise ValueError("box: bounds contain NaN")
        if np.any(lo > hi):
            i = int(np.flatnonzero(lo > hi)[0])
            raise ValueError(f"box: lo[{i}] = {lo[i]} > hi[{i}] = {hi[i]}")
        n = lo.size
        A = np.vstack((np.eye(n), -np.eye(n)))
        b = np.concatenate((hi, -lo))
        keep = np.isfinite(b)
        V = None
        if keep.all() and n == 2:
            V = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
            V = _planar.hull(V)
            if len(V) >= 3:
                return cls._raw(A[[2, 1, 3, 0]], b[[2, 1, 3, 0]], approximation, V)
        return cls._raw(A[keep], b[keep], approximation, V)

    @classmethod
    def from_vertices(cls, V: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """Convex hull of points ``V`` of shape ``(p, n)`` (lower-dimensional hulls allowed).

        Parameters
        ----------
        V : array_like
            Points ``(p, n)``, p ≥ 1.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            Their convex hull.

        Raises
        ------
        ValueError
            No points, or non-finite entries.
        """
        V = as_float_array(V, "from_vertices: V")
        if V.ndim != 2 or V.shape[0] == 0 or V.shape[1] == 0:
            raise ValueError(
                f"from_vertices: V must have shape (p, n) with p, n >= 1, got {V.shape}"
            )
        if not np.all(np.isfinite(V)):
            i = int(np.argwhere(~np.isfinite(V))[0][0])
            raise ValueError(f"from_vertices: point {i} is not finite")
        A, b, Vh = rep.hull_hrep(V)
        return cls._raw(A, b, approximation, Vh)

    @classmethod
    def _from_ccw(cls, V: np.ndarray, approximation: Approximation) -> Polytope:
        if len(V) == 0:
            return cls.empty(2, approximation)
        A, b = _planar.hrep_from_ccw(V)
        return cls._raw(A, b, approximation, V)

    @classmethod
    def full(cls, dim: int, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The whole space ``ℝ^dim`` (no rows).

        Parameters
        ----------
        dim : int
            The dimension.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            The whole space.
        """
        return cls._raw(
            np.zeros((0, int(dim))), np.zeros(0), approximation, empty=False, bounded=False
        )

    @classmethod
    def empty(cls, dim: int, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The empty set in ``ℝ^dim`` (canonical rows ``x₁ ≤ −1, −x₁ ≤ −1``).

        Parameters
        ----------
        dim : int
            The dimension.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            The empty set.
        """
        A, b = rep.empty_rows(int(dim))
        return cls._raw(A, b, approximation, np.empty((0, int(dim))))

    @classmethod
    def point(cls, x: Any, approximation: Approximation = Approximation.EXACT) -> Polytope:
        """The singleton ``{x}``.

        Parameters
        ----------
        x : array_like
            The point ``(n,)``.
        approximation : Approximation
            The flag of the result (default EXACT).

        Returns
        -------
        Polytope
            ``{x}``.
        """
        x = as_float_array(x, "point: x").reshape(-1)
        return cls.from_vertices(x.reshape(1, -1), approximation)

    def with_approximation(self, approximation: Approximation) -> Polytope:
        """The same set carrying another flag (shares arrays and cached data).

        Parameters
        ----------
        approximation : Approximation
            The new flag.

        Returns
        -------
        Polytope
            The same set with that flag.
        """
        obj = Polytope._raw(self.A, self.b, approximation)
        obj._cache.update(self._cache)
        obj._cache.pop("qp", None)
        return obj

    # -- basic queries --------------------------------------------------------------------------

    @property
    def dim(self) -> int:
        """Ambient dimension ``n``."""
        return int(self.A.shape[1])

    @property
    def n_constraints(self) -> int:
        """Number of rows ``m`` of the stored H-representation."""
        return int(self.A.shape[0])

    def __repr__(self) -> str:
        return (
            f"Polytope(dim={self.dim}, rows={self.n_constraints}, "
            f"approximation={self.approximation.name})"
        )

    def _check_dim(self, other: Any, what: str) -> None:
        if getattr(other, "dim", None) != self.dim:
            raise ValueError(
                f"{what}: dimension mismatch, {self.dim} vs {getattr(other, 'dim', other)!r}"
            )

    def is_empty(self) -> bool:
        """Whether the set is empty (to the tolerance of :mod:`.tolerance`)."""
        c = self._cache
        if "empty" not in c:
            if self.dim == 2 and rep.recession_trivial(self.A):
                c["bounded"] = True
                c["empty"] = len(self.vertices()) == 0
            else:
                c["empty"] = rep.is_empty(self.A, self.b)
        return c["empty"]

    def is_bounded(self) -> bool:
        """Whether the set is bounded (the empty set is bounded)."""
        c = self._cache
        if "bounded" not in c:
            if rep.recession_trivial(self.A):
                c["bounded"] = True
            else:
                c["bounded"] = self.is_empty()
        return c["bounded"]

    def _require_bounded(self, what: str) -> None:
        if not self.is_bounded():
            raise ValueError(f"{what}: the polyhedron is unbounded ({self!r})")

    def vertices(self) -> np.ndarray:
        """Vertices, shape ``(k, n)``; counter-clockwise in 2-D; ``(0, n)`` when empty.

        Raises
        ------
        ValueError
            If the set is unbounded.
        """
        c = self._cache
        if "vertices" not in c:
            if c.get("empty"):
                c["vertices"] = readonly(np.empty((0, self.dim)))
            else:
                self._require_bounded("vertices")
                c["vertices"] = readonly(rep.vertices(self.A, self.b))
                c["empty"] = len(c["vertices"]) == 0
        return c["vertices"]

    def _vertices_if_cheap(self) -> np.ndarray | None:
        if "vertices" in self._cache:
            return self._cache["vertices"]
        if self.dim <= 6 and self.is_bounded():
            return self.vertices()
        return None

    def contains(self, points: Any) -> np.ndarray | bool:
        """Membership of points, batched: shape ``(n,)`` → bool, ``(..., n)`` → bool array.

        Parameters
        ----------
        points : array_like
            One point ``(n,)`` or a batch ``(..., n)``.

        Returns
        -------
        bool or numpy.ndarray
            Membership (to the slack of the tolerance policy), shape ``(...)``.

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        p = points_arg(points, "contains: points")
        if p.ndim == 0 or p.shape[-1] != self.dim:
            raise ValueError(f"contains: points must have shape (..., {self.dim}), got {p.shape}")
        if np.isnan(p).any():
            raise ValueError("contains: points contain NaN")
        if self._cache.get("empty"):
            out = np.zeros(p.shape[:-1], dtype=bool)
        else:
            m = self.n_constraints
            X = p.reshape(-1, self.dim)
            rows = chunk_rows(
                m, "contains (points × facets)", (X.shape[0], m),
                f"{X.shape[0]} points against {m} facets in {self.dim}-D",
            )
            if X.shape[0] <= rows:
                out = (p @ self._At <= self._b_tol).all(axis=-1)
            else:  # chunked over points below MAX_DENSE_ENTRIES (exact)
                flat = np.empty(X.shape[0], dtype=bool)
                for s in range(0, X.shape[0], rows):
                    flat[s : s + rows] = (X[s : s + rows] @ self._At <= self._b_tol).all(axis=1)
                out = flat.reshape(p.shape[:-1])
        return bool(out) if p.ndim == 1 else out

    @property
    def _At(self) -> np.ndarray:
        c = self._cache
        if "At" not in c:
            c["At"] = np.ascontiguousarray(self.A.T)
        return c["At"]

    @property
    def _b_tol(self) -> np.ndarray:
        """Offsets relaxed by the layer tolerance (cached)."""
        c = self._cache
        if "b_tol" not in c:
            c["b_tol"] = self.b + slack(self.b)
        return c["b_tol"]

    def support(self, directions: Any) -> np.ndarray | float:
        """Support function ``h(d) = sup_{x∈P} d·x``, batched over rows of ``directions``.

        ``-inf`` for the empty set, ``+inf`` in unbounded directions. Exact (vertices in 2-D
        and for cached vertex sets, HiGHS otherwise).

        Parameters
        ----------
        directions : array_like
            One direction ``(n,)`` or a batch ``(k, n)``.

        Returns
        -------
        float or numpy.ndarray
            ``h(d)`` per direction.
        """
        d = as_float_array(directions, "support: directions")
        single = d.ndim == 1
        D = d.reshape(-1, d.shape[-1]) if d.ndim else d
        if d.ndim not in (1, 2) or D.shape[1] != self.dim:
            raise ValueError(
                f"support: directions must have shape ({self.dim},) or (k, {self.dim}), "
                f"got {d.shape}"
            )
        if not np.all(np.isfinite(D)):
            raise ValueError("support: directions must be finite")
        if self.is_empty():
            out = np.full(D.shape[0], -np.inf)
        else:
            V = self._vertices_if_cheap()
            if V is None:
                out = _lp.support(self.A, self.b, D)
            else:  # chunked over directions below MAX_DENSE_ENTRIES (exact)
                k = len(V)
                rows = chunk_rows(
                    k, "support (directions × vertices)", (D.shape[0], k),
                    f"{D.shape[0]} directions against {k} vertices and "
                    f"{self.n_constraints} facets in {self.dim}-D",
                )
                if D.shape[0] <= rows:
                    out = (D @ V.T).max(axis=1)
                else:
                    out = np.concatenate(
                        [(D[s : s + rows] @ V.T).max(axis=1) for s in range(0, D.shape[0], rows)]
                    )
        return float(out[0]) if single else out

    # -- binary operations ----------------------------------------------------------------------

    def intersect(self, other: Polytope | PolytopeUnion) -> Polytope | PolytopeUnion:
        """``P ∩ Q`` (exact; monotone in both). With a union, returns a union.

        Parameters
        ----------
        other : Polytope or PolytopeUnion
            The second set.

        Returns
        -------
        Polytope or PolytopeUnion
            The intersection (a union if ``other`` is one).

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        from .union import PolytopeUnion

        if isinstance(other, PolytopeUnion):
            return other.intersect(self)
        if not isinstance(other, Polytope):
            raise TypeError(f"intersect: expected Polytope or PolytopeUnion, got {type(other)}")
        self._check_dim(other, "intersect")
        flag = combine(self.approximation, other.approximation)
        if self._cache.get("empty") or other._cache.get("empty"):
            return Polytope.empty(self.dim, flag)
        A = np.vstack((self.A, other.A))
        b = np.concatenate((self.b, other.b))
        return Polytope._raw(A, b, flag)

    def minkowski_sum(self, other: Polytope) -> Polytope:
        """``P ⊕ Q = {p + q}`` (exact; monotone in both).

        2-D: merge of edge sequences. Bounded n-D: hull of vertex sums (qhull). Unbounded:
        Fourier–Motzkin projection of the lifted set. A :class:`Ball` is not a polytope: use
        ``ball.outer_polytope(n)`` or ``ball.inner_polytope(n)`` explicitly.

        Parameters
        ----------
        other : Polytope
            The second summand.

        Returns
        -------
        Polytope
            The sum.

        Raises
        ------
        TypeError
            ``other`` is not a polytope.
        SetTooLargeError
            The n-D candidate points would exceed the dense-array cap.
        """
        if not isinstance(other, Polytope):
            raise TypeError(
                f"minkowski_sum: expected a Polytope, got {type(other).__name__}; "
                "approximate a Ball with inner_polytope(n)/outer_polytope(n) first"
            )
        self._check_dim(other, "minkowski_sum")
        flag = combine(self.approximation, other.approximation)
        if self.is_empty() or other.is_empty():
            return Polytope.empty(self.dim, flag)
        if self.is_bounded() and other.is_bounded():
            if self.dim == 2:
                V = _planar.minkowski(self.vertices(), other.vertices())
                return Polytope._from_ccw(V, flag)
            P, Q = self.vertices(), other.vertices()
            guard_entries(
                "minkowski_sum (candidate points p + q)", (len(P), len(Q), self.dim),
                f"operands with {len(P)} and {len(Q)} vertices and {self.n_constraints} and "
                f"{other.n_constraints} facets in {self.dim}-D",
            )
            S = (P[:, None, :] + Q[None, :, :]).reshape(-1, self.dim)
            A, b, Vh = rep.hull_hrep(S)
            return Polytope._raw(A, b, flag, Vh)
        n = self.dim
        # {(z, x) : A_P x ≤ b_P, A_Q (z − x) ≤ b_Q}, eliminate x
        Al = np.vstack(
            (np.hstack((np.zeros((self.n_constraints, n)), self.A)), np.hstack((other.A, -other.A)))
        )
        bl = np.concatenate((self.b, other.b))
        A, b = rep.fourier_motzkin(Al, bl, n)
        return Polytope._from_rows(A, b, flag)

    def pontryagin_difference(self, other: Polytope | Ball) -> Polytope:
        """``P ⊖ Q = {x : x + Q ⊆ P}`` with rows ``b_i − h_Q(a_i)`` (exact for any H-rep of P).

        Monotone in ``P``, antitone in ``Q`` (the flag of ``Q`` is flipped). ``Q`` may be a
        :class:`Polytope` or a :class:`Ball` (``h(d) = c·d + r‖d‖``) or anything with ``dim`` and
        ``support``.

        Parameters
        ----------
        other : Polytope or Ball
            The set eroded by (anything with ``dim`` and ``support``).

        Returns
        -------
        Polytope
            ``P ⊖ Q``.
        """
        if not hasattr(other, "support") or not hasattr(other, "approximation"):
            raise TypeError(f"pontryagin_difference: unsupported operand {type(other).__name__}")
        self._check_dim(other, "pontryagin_difference")
        flag = combine(self.approximation, flip(other.approximation))
        if isinstance(other, Polytope) and other.is_empty():
            return Polytope.full(self.dim, flag)
        if self.is_empty():
            return Polytope.empty(self.dim, flag)
        if self.n_constraints == 0:
            return Polytope.full(self.dim, flag)
        h = np.asarray(other.support(self.A), dtype=float)
        return Polytope._from_rows(self.A, self.b - h, flag)

    def affine_image(self, M: Any, c: Any = None) -> Polytope:
        """``{M x + c : x ∈ P}`` for ``M`` of shape ``(k, n)`` (exact, singular maps included).

        Invertible square ``M``: rows ``A M⁻¹``. Bounded sets: hull of mapped vertices (a singular
        map gives a lower-dimensional image, stored with opposite row pairs). Unbounded sets:
        Fourier–Motzkin elimination of the kernel directions.

        Parameters
        ----------
        M : array_like
            ``(k, n)`` matrix.
        c : array_like, optional
            Offset (default 0).

        Returns
        -------
        Polytope
            The image.

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        M = check_matrix(M, "affine_image: M", (None, self.dim))
        k = M.shape[0]
        c = np.zeros(k) if c is None else check_vector(c, "affine_image: c", k)
        flag = self.approximation
        if self.is_empty():
            return Polytope.empty(k, flag)
        if k == self.dim:
            s = np.linalg.svd(M, compute_uv=False)
            if s[-1] > 1e-10 * max(1.0, s[0]):
                Minv = np.linalg.inv(M)
                V = None
                if "vertices" in self._cache:
                    V = self._cache["vertices"] @ M.T + c
                    if k == 2 and len(V) >= 3:
                        V = _planar.start_lowest(V if np.linalg.det(M) > 0 else V[::-1])
                A = self.A @ Minv
                b = self.b + A @ c
                nrm = np.linalg.norm(A, axis=1)
                return Polytope._raw(A / nrm[:, None], b / nrm, flag, V)
        if self.is_bounded():
            A, b, Vh = rep.hull_hrep(self.vertices() @ M.T + c)
            return Polytope._raw(A, b, flag, Vh)
        A, b = rep.project_rows(self.A, self.b, M, c)
        return Polytope._from_rows(A, b, flag)

    def preimage(self, M: Any, c: Any = None) -> Polytope:
        """``{x : M x + c ∈ P}`` for ``M`` of shape ``(n, k)``: rows ``A M``, offsets ``b − A c``.

        Exact for any ``M``; a singular ``M`` gives an unbounded (cylindrical) set.

        Parameters
        ----------
        M : array_like
            ``(n, k)`` matrix.
        c : array_like, optional
            Offset (default 0).

        Returns
        -------
        Polytope
            The preimage (in ``ℝᵏ``).

        Raises
        ------
        ValueError
            Wrong dimension or non-finite entries.
        """
        M = check_matrix(M, "preimage: M", (self.dim, None))
        c = np.zeros(self.dim) if c is None else check_vector(c, "preimage: c", self.dim)
        k = M.shape[1]
        flag = self.approximation
        if self._cache.get("empty"):
            return Polytope.empty(k, flag)
        A, b = self.A @ M, self.b - self.A @ c
        V = None
        if "vertices" in self._cache and k == self.dim:
            s = np.linalg.svd(M, compute_uv=False)
            if s[-1] > 1e-10 * max(1.0, s[0]):
                V = np.linalg.solve(M, (self._cache["vertices"] - c).T).T
                if k == 2 and len(V) >= 3:
                    V = _planar.start_lowest(V if np.linalg.det(M) > 0 else V[::-1])
        return Polytope._from_rows(A, b, flag, V)

    def translate(self, t: Any) -> Polytope:
        """``P + t`` (exact).

        Parameters
        ----------
        t : array_like
            The translation ``(n,)``.

        Returns
        -------
        Polytope
            ``P + t``.
        """
        t = check_vector(t, "translate: t", self.dim)
        V = self._cache.get("vertices")
        return Polytope._raw(
            self.A, self.b + self.A @ t, self.approximation, None if V is None else V + t
        )

    def project(self, dims: Sequence[int]) -> Polytope:
        """Projection onto the coordinates ``dims`` (in that order); exact.

        Parameters
        ----------
        dims : sequence of int
            The coordinates kept, in that order.

        Returns
        -------
        Polytope
            The projection.

        Raises
        ------
        ValueError
            An index out of range or repeated.
        """
        dims = list(dims)
        if (
            not dims
            or any(not (0 <= int(d) < self.dim) for d in dims)
            or len(set(dims)) != len(dims)
        ):
            raise ValueError(
                f"project: dims must be distinct indices in [0, {self.dim}), got {dims}"
            )
        M = np.eye(self.dim)[dims]
        return self.affine_image(M)

    def convex_hull(self, *others: Polytope) -> Polytope:
        """Convex hull of this and other bounded polytopes (exact, monotone).

        Parameters
        ----------
        *others : Polytope
            More bounded polytopes of the same dimension.

        Returns
        -------
        Polytope
            The hull.

        Raises
        ------
        ValueError
            An unbounded set or another dimension.
        """
        sets = (self, *others)
        for s in sets:
            self._check_dim(s, "convex_hull")
            s._require_bounded("convex_hull")
        flag = combine(s.approximation for s in sets)
        pts = [s.vertices() for s in sets if not s.is_empty()]
        if not pts:
            return Polytope.empty(self.dim, flag)
        return Polytope.from_vertices(np.vstack(pts), flag)

    def is_subset(self, other: Polytope | PolytopeUnion | Ball, strict: bool = False) -> bool:
        """``P ⊆ Q`` to tolerance; ``Q`` a :class:`Polytope`, :class:`PolytopeUnion` or Ball.

        For a union, parts of ``P`` outside ``Q`` thinner than ``10·ATOL·scale`` are ignored
        (``strict=True``: thinner than ``ATOL·scale``), see :meth:`difference`.

        Polytope: ``h_P(a_j) ≤ b_j`` for every row of ``Q``. Union: ``P`` minus the pieces is
        empty (exact for full-dimensional ``P``; lower-dimensional ``P`` is reduced to its
        affine hull first). Ball: every vertex of ``P`` is in the ball.

        Parameters
        ----------
        other : Polytope, PolytopeUnion or Ball
            The candidate superset.
        strict : bool
            For a union: ignore only slivers thinner than ``ATOL·scale``.

        Returns
        -------
        bool
            Whether ``P ⊆ other`` to tolerance.
        """
        from .ball import Ball
        from .union import PolytopeUnion

        self._check_dim(other, "is_subset")
        if self.is_empty():
            return True
        if isinstance(other, Polytope):
            if other.is_empty():
                return False
            if other.n_constraints == 0:
                return True
            h = np.asarray(self.support(other.A))
            return bool(np.all(h <= other.b + slack(other.b) + LP_TOL * (self.dim > 2)))
        if isinstance(other, Ball):
            if not self.is_bounded():
                return False
            return bool(np.all(other.contains(self.vertices())))
        if isinstance(other, PolytopeUnion):
            return _subset_of_union(self, other, strict)
        raise TypeError(f"is_subset: unsupported operand {type(other).__name__}")

    def equals(self, other: Polytope) -> bool:
        """Set equality to tolerance (mutual containment).

        Parameters
        ----------
        other : Polytope
            The second set.

        Returns
        -------
        bool
            Whether the sets are equal to tolerance.
        """
        return self.is_subset(other) and other.is_subset(self)

    def difference(
        self, other: Polytope | PolytopeUnion, keep_thin: bool = False, *, _width: float = 10.0
    ) -> PolytopeUnion:
        """``cl(P \\ Q)`` as a union of polytopes with pairwise disjoint interiors.

        Pieces ``P ∩ {a_j x ≥ b_j} ∩ {a_i x ≤ b_i, i < j}`` over the irredundant rows of ``Q``
        that cut ``P``; pieces without interior (inradius-like width ``2·area/perimeter`` in 2-D,
        Chebyshev radius otherwise, below ``10·ATOL·scale``) are dropped. For full-dimensional
        ``P`` the result is the closure of ``P \\ Q`` up to such slivers (flag: ``P``'s, combined
        with ``Q``'s flipped); for lower-dimensional ``P`` it is computed in ``P``'s affine hull.
        With ``keep_thin=True`` every nonempty piece is kept: the result then covers
        ``P \\ Q`` with no tolerance loss (possibly plus lower-dimensional pieces on ``∂Q``), the
        sound side when the difference is subtracted again (union ⊖).

        Parameters
        ----------
        other : Polytope or PolytopeUnion
            The set removed.
        keep_thin : bool
            Keep pieces without interior (default: drop them).

        Returns
        -------
        PolytopeUnion
            Pieces with pairwise disjoint interiors.
        """
        from .union import PolytopeUnion

        if isinstance(other, PolytopeUnion):
            self._check_dim(other, "difference")
            pieces = [self]
            for q in other.pieces:
                nxt: list[Polytope] = []
                for p in pieces:
                    nxt.extend(p.difference(q, keep_thin, _width=_width).pieces)
                pieces = nxt
            flag = combine(self.approximation, flip(other.approximation))
            return PolytopeUnion(tuple(p.with_approximation(flag) for p in pieces), self.dim, flag)
        if not isinstance(other, Polytope):
            raise TypeError(f"difference: unsupported operand {type(other).__name__}")
        self._check_dim(other, "difference")
        flag = combine(self.approximation, flip(other.approximation))
        if self.is_empty():
            return PolytopeUnion((), self.dim, flag)
        me = self.with_approximation(flag)
        if other.is_empty():
            return PolytopeUnion((me,), self.dim, flag)
        hull = self._affine_hull()
        if hull is not None:
            x0, N = hull
            if N.shape[1] == 0:
                inside = other.contains(x0)
                return PolytopeUnion(() if inside else (me,), self.dim, flag)
            red = Polytope._from_rows(self.A @ N, self.b - self.A @ x0)
            red_q = other.preimage(N, x0)
            parts = red.difference(red_q, keep_thin, _width=_width)
            pieces = tuple(p.affine_image(N, x0).with_approximation(flag) for p in parts.pieces)
            return PolytopeUnion(pieces, self.dim, flag)
        # rows of Q that actually cut P
        h = np.asarray(self.support(other.A))
        cut = h > other.b + slack(other.b)
        if not cut.any():
            return PolytopeUnion((), self.dim, flag)  # P ⊆ Q
        Q = other.remove_redundancy() if other.n_constraints > 2 * other.dim + 4 else other
        h = np.asarray(self.support(Q.A))
        cut = np.flatnonzero(h > Q.b + slack(Q.b))
        pieces: list[Polytope] = []
        A_acc, b_acc = self.A, self.b
        inter = self.intersect(Q)
        if inter.is_empty() or not (keep_thin or inter._has_interior(_width)):
            return PolytopeUnion((me,), self.dim, flag)
        for j in cut:
            A = np.vstack((A_acc, -Q.A[j : j + 1]))
            b = np.concatenate((b_acc, -Q.b[j : j + 1]))
            piece = Polytope._raw(A, b, flag)
            if not piece.is_empty() and (keep_thin or piece._has_interior(_width)):
                pieces.append(piece.remove_redundancy())
            A_acc = np.vstack((A_acc, Q.A[j : j + 1]))
            b_acc = np.concatenate((b_acc, Q.b[j : j + 1]))
        return PolytopeUnion(tuple(pieces), self.dim, flag)

    # -- derived sets ----------------------------------------------------------------------------

    def _affine_hull(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``None`` if full-dimensional, else ``(x0, N)`` with the set inside ``x0 + span N``."""
        c = self._cache
        if "affine_hull" not in c:
            if self.dim == 2 and self.is_bounded():
                V = self.vertices()
                if len(V) >= 3:
                    c["affine_hull"] = None
                elif len(V) == 2:
                    d = (V[1] - V[0]) / np.linalg.norm(V[1] - V[0])
                    c["affine_hull"] = (V[0].copy(), d.reshape(2, 1))
                else:
                    c["affine_hull"] = (V[0].copy(), np.zeros((2, 0)))
            else:
                _, r = _lp.deepest_point(self.A, self.b, r_max=1.0)
                if r > rep.FLAT:
                    c["affine_hull"] = None
                else:
                    eq = rep.implicit_equalities(self.A, self.b)
                    if not eq.any():
                        c["affine_hull"] = None
                    else:
                        x0, N, _ = rep.affine_param(self.A[eq], self.b[eq])
                        c["affine_hull"] = (x0, N)
        return c["affine_hull"]

    def _has_interior(self, width: float = 10.0) -> bool:
        """Nonempty interior, i.e. a width (2·area/perimeter in 2-D, Chebyshev radius otherwise)
        above ``width·ATOL·scale``."""
        if self.is_empty():
            return False
        if self.dim == 2 and self.is_bounded():
            V = self.vertices()
            if len(V) < 3:
                return False
            return 2 * _planar.area(V) / _planar.perimeter(V) > width * ATOL * max(
                1.0, float(np.max(np.abs(V)))
            )
        _, r = _lp.deepest_point(self.A, self.b, r_max=1.0)
        return r > width * ATOL * max(1.0, float(np.max(np.abs(self.b))) if self.b.size else 1.0)

    def is_full_dimensional(self) -> bool:
        """Whether the set has nonempty interior."""
        return self._has_interior()

    def chebyshev_ball(self) -> Ball:
        """The largest inscribed ball (Chebyshev center and radius; radius 0 for flat sets).

        Raises
        ------
        ValueError
            If the set is empty or unbounded (infinite radius).
        """
        from .ball import Ball

        if self.is_empty():
            raise ValueError("chebyshev_ball: the polytope is empty")
        x, r = _lp.deepest_point(self.A, self.b)
        if not np.isfinite(r):
            raise ValueError("chebyshev_ball: unbounded polyhedron, the radius is infinite")
        return Ball(x, max(r, 0.0), self.approximation)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Coordinate bounds ``(lo, hi)`` (may be infinite for unbounded sets; cached)."""
        c = self._cache
        if "bounds" not in c:
            V = self._vertices_if_cheap()
            if V is not None and len(V):
                c["bounds"] = (V.min(axis=0), V.max(axis=0))
            else:
                c["bounds"] = self._bounds_lp()
        return c["bounds"]

    def _bounds_lp(self) -> tuple[np.ndarray, np.ndarray]:
        E = np.eye(self.dim)
        hi = np.asarray(self.support(E), dtype=float).reshape(self.dim)
        lo = -np.asarray(self.support(-E), dtype=float).reshape(self.dim)
        return lo, hi

    def bounding_box(self) -> Polytope:
        """Smallest axis-aligned box containing the set (exact; keeps the flag)."""
        if self.is_empty():
            return Polytope.empty(self.dim, self.approximation)
        lo, hi = self.bounds()
        return Polytope.box(lo, hi, self.approximation)

    def remove_redundancy(self) -> Polytope:
        """The same set with an irredundant H-representation.

        2-D bounded: rows from the CCW vertex cycle. n-D bounded full-dimensional: the
        irredundant rows are the vertices of the dual hull ``{a_i / (b_i − a_i·c)}`` (qhull).
        Otherwise one LP per row.
        """
        flag = self.approximation
        if self.is_empty():
            return Polytope.empty(self.dim, flag)
        if self._cache.get("irredundant"):
            return self
        if self.is_bounded() and (self.dim <= 2):
            V = self.vertices()
            A, b, Vh = rep.hull_hrep(V)
            return Polytope._raw(A, b, flag, Vh, irredundant=True)
        if self.is_bounded():
            c, r = _lp.deepest_point(self.A, self.b)
            if r > rep.FLAT:
                D = self.A / (self.b - self.A @ c)[:, None]
                try:
                    idx = np.sort(ConvexHull(D).vertices)
                    A, b = rep.unique_rows(self.A[idx], self.b[idx])
                    V = self._cache.get("vertices")
                    return Polytope._raw(A, b, flag, V, irredundant=True)
                except QhullError:
                    pass
        A, b = rep.unique_rows(self.A, self.b)
        keep = rep.irredundant_lp(A, b)
        return Polytope._raw(A[keep], b[keep], flag, self._cache.get("vertices"), irredundant=True)

    def volume(self) -> float:
        """Lebesgue volume (area in 2-D); 0 for flat/empty sets, ``inf`` if unbounded (cached)."""
        c = self._cache
        if "volume" not in c:
            c["volume"] = self._volume()
        return c["volume"]

    def _volume(self) -> float:
        if self.is_empty():
            return 0.0
        if not self.is_bounded():
            return np.inf
        V = self.vertices()
        if self.dim == 1:
            return float(V.max() - V.min())
        if self.dim == 2:
            return _planar.area(V)
        if self._affine_hull() is not None:
            return 0.0
        return float(ConvexHull(V).volume)

    def sample(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """``n`` independent uniform samples, by rejection in the bounding box.

        Parameters
        ----------
        n
            Number of points.
        rng
            A ``numpy.random.Generator`` or a seed.

        Raises
        ------
        ValueError
            For empty, unbounded or lower-dimensional sets (uniform measure undefined), or if the
            acceptance rate is below 1e-6.
        """
        n = check_count(n, "sample: n")
        rng = np.random.default_rng(rng)
        if self.is_empty():
            raise ValueError("sample: the polytope is empty")
        self._require_bounded("sample")
        if not self._has_interior():
            raise ValueError("sample: the polytope is lower-dimensional (no uniform measure)")
        lo, hi = self.bounds()
        ratio = self.volume() / float(np.prod(hi - lo))
        if ratio < 1e-6:
            raise ValueError(f"sample: rejection acceptance rate too small ({ratio:.2e})")
        out: list[np.ndarray] = []
        got = 0
        while got < n:
            k = int(1.2 * (n - got) / ratio) + 16
            X = rng.uniform(lo, hi, size=(k, self.dim))
            X = X[np.all(X @ self.A.T <= self.b, axis=1)]
            out.append(X)
            got += len(X)
        return np.vstack(out)[:n] if out else np.empty((0, self.dim))

    def closest_point(self, points: Any) -> np.ndarray:
        """Euclidean projection onto the set, batched: ``(n,)`` → ``(n,)``, ``(k, n)`` → ``(k, n)``.

        2-D bounded: exact closed form (points inside are returned; otherwise the nearest of the
        projections on the edge segments). 1-D: clipping. Otherwise a QP (Clarabel through a
        cached parametrized cvxpy problem, built once per polytope).

        Parameters
        ----------
        points : array_like
            One point ``(n,)`` or a batch ``(..., n)``.

        Returns
        -------
        numpy.ndarray
            The projections, same shape as ``points``.

        Raises
        ------
        ValueError
            Empty set, or wrong dimension.
        """
        p = points_arg(points, "closest_point: points")
        if p.ndim not in (1, 2) or p.shape[-1] != self.dim:
            raise ValueError(
                f"closest_point: points must have shape ({self.dim},) or (k, {self.dim}), "
                f"got {p.shape}"
            )
        if not np.isfinite(p).all():
            raise ValueError("closest_point: points must be finite")
        edges = self._cache.get("edges")
        if edges is not None:  # hot path (2-D, bounded, nonempty; edges cached)
            if p.ndim == 1:
                return _planar.closest_point_single(edges, self._At, self._b_tol, p)
            return _planar.closest_point(edges, self._At, self._b_tol, p)
        if self.is_empty():
            raise ValueError("closest_point: the polytope is empty")
        P = p.reshape(-1, self.dim)
        if self.dim == 2 and self.is_bounded():
            edges = self._cache["edges"] = _planar.edge_data(self.vertices())
            out = _planar.closest_point(edges, self._At, self._b_tol, P)
        elif self.dim == 1:
            lo, hi = rep.interval(self.A, self.b)
            out = np.clip(P, lo, hi)
        else:
            out = self._closest_qp(P)
        return out[0] if p.ndim == 1 else out

    def _closest_qp(self, P: np.ndarray) -> np.ndarray:
        import cvxpy as cp

        if "qp" not in self._cache:
            x = cp.Variable(self.dim)
            prm = cp.Parameter(self.dim)
            cons = [self.A @ x <= self.b] if self.n_constraints else []
            prob = cp.Problem(cp.Minimize(cp.sum_squares(x - prm)), cons)
            self._cache["qp"] = (prob, x, prm)
        prob, x, prm = self._cache["qp"]
        out = np.empty_like(P)
        tol = slack(self.b)
        for k, q in enumerate(P):
            if np.all(self.A @ q <= self.b + tol):
                out[k] = q
                continue
            prm.value = q
            prob.solve(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
            if prob.status not in ("optimal", "optimal_inaccurate"):
                raise RuntimeError(f"closest_point: QP status {prob.status}")
            out[k] = rep.polish_projection(self.A, self.b, q, np.asarray(x.value))
        return out

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Draw a bounded 2-D polytope on matplotlib axes (imported lazily); returns the patch.

        Keyword arguments go to :class:`matplotlib.patches.Polygon` (defaults: translucent face,
        edge drawn). Segments and points are drawn as lines/markers.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (default: the current axes).
        **kwargs
            Passed to matplotlib.

        Returns
        -------
        matplotlib.artist.Artist
            The patch or line.

        Raises
        ------
        ValueError
            Not 2-D or unbounded.
        """
        from .plotting import plot_polytope

        return plot_polytope(self, ax, **kwargs)




def _subset_of_union(P: Polytope, U: PolytopeUnion, strict: bool = False) -> bool:
    from .union import PolytopeUnion

    if any(P.is_subset(q) for q in U.pieces):
        return True
    hull = P._affine_hull()
    if hull is not None:
        x0, N = hull
        if N.shape[1] == 0:
            return bool(U.contains(x0))
        red = Polytope._from_rows(P.A @ N, P.b - P.A @ x0)
        pieces = tuple(q.preimage(N, x0) for q in U.pieces)
        pieces = tuple(q for q in pieces if not q.is_empty())
        return _subset_of_union(red, PolytopeUnion(pieces, N.shape[1]), strict)
    rest = P.difference(U, _width=1.0 if strict else 10.0)
    return rest.is_empty()


def convex_hull(*sets: Polytope) -> Polytope:
    """Convex hull of bounded polytopes (exact).

    Parameters
    ----------
    *sets : Polytope
        Bounded polytopes of one dimension (at least one).

    Returns
    -------
    Polytope
        Their hull.

    Raises
    ------
    ValueError
        No set given.
    """
    if not sets:
        raise ValueError("convex_hull: need at least one set")
    return sets[0].convex_hull(*sets[1:])
