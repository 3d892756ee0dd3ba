"""Hypothesis strategies shared by the set-layer tests."""

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from hierstl.sets import Polytope


def _points(n_min: int, n_max: int, dim: int, scale: float = 5.0):
    return st.integers(n_min, n_max).flatmap(
        lambda k: st.lists(
            st.lists(
                st.floats(-scale, scale, allow_nan=False, allow_infinity=False, width=32),
                min_size=dim,
                max_size=dim,
            ),
            min_size=k,
            max_size=k,
        )
    )


@st.composite
def polygons(draw, n_min: int = 3, n_max: int = 10, scale: float = 5.0, min_area: float = 0.05):
    """Full-dimensional convex polygons: hulls of random points (area >= min_area)."""
    pts = np.array(draw(_points(n_min, n_max, 2, scale)), dtype=float)
    try:
        h = ConvexHull(pts)
    except Exception:  # degenerate point sets are rejected
        assume(False)
    assume(h.volume >= min_area)
    return Polytope.from_vertices(pts)


@st.composite
def polytopes(draw, dim: int, n_min: int | None = None, n_max: int = 12, scale: float = 5.0):
    """Full-dimensional polytopes in ``dim`` dimensions (hulls of random points)."""
    n_min = dim + 2 if n_min is None else n_min
    pts = np.array(draw(_points(n_min, n_max, dim, scale)), dtype=float)
    try:
        h = ConvexHull(pts)
    except Exception:  # degenerate point sets are rejected
        assume(False)
    assume(h.volume >= 0.05)
    return Polytope.from_vertices(pts)


def seeds():
    return st.integers(0, 2**31 - 1)


def rng_of(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)
