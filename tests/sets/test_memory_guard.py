"""The dense-array cap of the n-D set kernels (``hierstl.sets.memory.MAX_DENSE_ENTRIES``).

Chunked kernels must give exactly the unchunked answer under a tiny cap; kernels that cannot be
chunked must refuse with :class:`SetTooLargeError` before allocating, naming the operation, the
array shape and the operands' facet counts.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from hierstl.errors import SetTooLargeError
from hierstl.sets import Polytope
from hierstl.sets import _representation as representation_module
from hierstl.sets import memory as memory_module

from .strategies import rng_of, seeds


def _sorted_rows(V: np.ndarray) -> np.ndarray:
    return V[np.lexsort(np.round(V, 9).T[::-1])]


@given(seeds(), st.integers(3, 4), st.integers(8, 30))
def test_chunked_vertex_check_is_exact(seed, dim, k):
    """Under a cap that forces one-row chunks, hull vertices and facets equal those of the
    default cap, and (points in general position) the vertices are qhull's hull vertices."""
    pts = rng_of(seed).standard_normal((k, dim))
    ref = Polytope.from_vertices(pts)
    m = ref.n_constraints
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(memory_module, "MAX_DENSE_ENTRIES", max(m, k * dim))  # one row per chunk
        small = Polytope.from_vertices(pts)
    np.testing.assert_array_equal(small.A, ref.A)
    np.testing.assert_array_equal(_sorted_rows(small.vertices()), _sorted_rows(ref.vertices()))
    oracle = pts[np.unique(ConvexHull(pts).vertices)]
    np.testing.assert_allclose(_sorted_rows(small.vertices()), _sorted_rows(oracle))


@given(seeds())
def test_chunked_point_deduplication_is_exact(seed):
    """Vertex enumeration of an H-polytope with repeated qhull intersections (a 3-D cube cut by
    redundant copies of its facets) gives the 8 corners under a one-row-chunk cap."""
    rng = rng_of(seed)
    cube = Polytope.box(-np.ones(3), np.ones(3))
    A = np.vstack((cube.A, cube.A))
    b = np.concatenate((cube.b, cube.b + rng.uniform(0, 1e-12, cube.b.size)))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(memory_module, "MAX_DENSE_ENTRIES", 8 * 3)
        V = Polytope(A, b).vertices()
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3)).reshape(3, -1).T
    np.testing.assert_allclose(_sorted_rows(V), _sorted_rows(corners), atol=1e-9)


def test_minkowski_sum_refuses_before_allocating(monkeypatch):
    P = Polytope.box(np.zeros(3), np.ones(3))
    monkeypatch.setattr(memory_module, "MAX_DENSE_ENTRIES", 8 * 8 * 3 - 1)
    with pytest.raises(SetTooLargeError) as info:
        P.minkowski_sum(P)
    msg = str(info.value)
    for fragment in ("minkowski_sum", "8 × 8 × 3", "6 and 6 facets", "3-D", "MAX_DENSE_ENTRIES"):
        assert fragment in msg, msg
    assert isinstance(info.value, MemoryError)
    monkeypatch.setattr(memory_module, "MAX_DENSE_ENTRIES", 8 * 8 * 3)
    assert P.minkowski_sum(P).equals(Polytope.box(np.zeros(3), 2 * np.ones(3)))


def test_vertex_check_refuses_when_one_row_exceeds_the_cap(monkeypatch):
    """A hull with more facets than the cap cannot even be checked one point at a time."""
    pts = rng_of(0).standard_normal((40, 3))
    m = Polytope.from_vertices(pts).n_constraints
    monkeypatch.setattr(memory_module, "MAX_DENSE_ENTRIES", m - 1)
    with pytest.raises(SetTooLargeError, match=rf"true_vertices.*1 × {m}.*hull's {m} facets"):
        Polytope.from_vertices(pts)


@given(seeds(), st.integers(3, 4))
def test_chunked_contains_and_support_are_exact(seed, dim):
    """Batched membership and support under a cap that forces chunks of a few rows equal the
    default-cap answers (and membership agrees with a direct ``A x ≤ b`` evaluation)."""
    rng = rng_of(seed)
    P = Polytope.from_vertices(rng.standard_normal((12, dim)))
    X = rng.uniform(-2, 2, (5, 7, dim))
    D = rng.standard_normal((40, dim))
    ref_in, ref_h = P.contains(X), P.support(D)
    cap = 3 * max(P.n_constraints, len(P.vertices()))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(memory_module, "MAX_DENSE_ENTRIES", cap)
        got_in, got_h = P.contains(X), P.support(D)
    np.testing.assert_array_equal(got_in, ref_in)
    np.testing.assert_array_equal(got_h, ref_h)
    direct = np.all(X @ P.A.T <= P.b + 1e-9, axis=-1)
    np.testing.assert_array_equal(got_in, direct)
    np.testing.assert_allclose(got_h, (D @ P.vertices().T).max(axis=1))


def test_qhull_failure_is_named(monkeypatch):
    """A qhull failure in n-D vertex enumeration is reported with the dimension and facet count
    (the real trigger, a 6-D polytope with ~757k facets, is too slow for a unit test)."""
    from scipy.spatial import QhullError

    def failing(*args, **kwargs):
        raise QhullError("QH6271 qhull topology error (qh_check_dupridge): wide merge")

    monkeypatch.setattr(representation_module, "HalfspaceIntersection", failing)
    P = Polytope(np.vstack((np.eye(3), -np.eye(3), [[1.0, 1.0, 1.0]])), np.ones(7))
    with pytest.raises(ValueError, match=r"vertex enumeration: qhull failed on a 3-D polytope "
                                         r"with 7 facets .*QH6271"):
        P.vertices()
