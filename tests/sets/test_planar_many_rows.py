"""2-D vertex enumeration of many rows: O(m log m) (no pairwise kernel over all rows).

Before, every call compared every pair of rows in one compiled loop: 30,000 rows took 13 s,
100,000 more than 120 s, and an interrupt (SIGALRM) was not delivered until it ended. Now the
rows that can be edges are found first (a Chebyshev LP and a 2-D hull of the dual points), and
the pairwise kernel only sees those.
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import expect
from hypothesis import given, settings
from hypothesis import strategies as st

from hierstl.errors import SetTooLargeError
from hierstl.sets import Polytope, _planar


def _random_rows(m: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    th = rng.uniform(0.0, 2.0 * np.pi, m)
    return np.column_stack((np.cos(th), np.sin(th))), rng.uniform(1.0, 2.0, m)


def _kernel_on_all_rows(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    V, _N, _h, _src, _lo, _hi, cnt, flags = _planar.polygons_from_rows(A[None], b[None])
    assert flags[0, 0]
    return _planar.hull(V[0, :cnt[0]])


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(_planar.DIRECT_ROWS + 1, 600), st.integers(0, 2**31))
def test_many_rows_give_the_vertices_of_the_pairwise_kernel(m, seed):
    A, b = _random_rows(m, seed)
    V = _planar.vertices_from_hrep(A, b)
    ref = _kernel_on_all_rows(A, b)
    assert V.shape == ref.shape
    np.testing.assert_allclose(V, ref, atol=1e-9)


def test_the_pairwise_kernel_never_sees_all_of_many_rows(monkeypatch):
    seen: list[int] = []
    kernel = _planar.polygons_from_rows

    def recording(N, h):
        seen.append(h.shape[1])
        return kernel(N, h)

    monkeypatch.setattr(_planar, "polygons_from_rows", recording)
    A, b = _random_rows(30_000, 1)
    V = Polytope(A, b).vertices()
    assert len(V) >= 3 and Polytope(A, b).contains(V).all()
    assert seen and max(seen) <= _planar.KERNEL_ROWS  # was 30,000: 9·10⁸ pairs


def test_a_polygon_of_only_edges_is_enumerated_edge_by_edge(monkeypatch):
    monkeypatch.setattr(_planar, "KERNEL_ROWS", 100)
    th = np.linspace(0.0, 2.0 * np.pi, 500, endpoint=False)
    A = np.column_stack((np.cos(th), np.sin(th)))
    V = _planar.vertices_from_hrep(A, np.ones(500))
    np.testing.assert_allclose(V, _kernel_on_all_rows(A, np.ones(500)), atol=1e-9)


def test_empty_and_flat_sets_of_many_rows(monkeypatch):
    A, b = _random_rows(200, 2)
    empty = np.vstack((A, [[1.0, 0.0], [-1.0, 0.0]]))
    assert _planar.vertices_from_hrep(empty, np.concatenate((b, [-3.0, 2.0]))).shape == (0, 2)
    flat_A = np.vstack((A, [[0.0, 1.0], [0.0, -1.0]]))
    flat_b = np.concatenate((b, [0.0, 0.0]))
    seg = _planar.vertices_from_hrep(flat_A, flat_b)
    assert seg.shape == (2, 2) and np.allclose(seg[:, 1], 0.0)
    monkeypatch.setattr(_planar, "KERNEL_ROWS", 100)
    with expect(SetTooLargeError, "vertices", "without interior", "KERNEL_ROWS"):
        _planar.vertices_from_hrep(flat_A, flat_b)


@pytest.mark.parametrize("m", [_planar.DIRECT_ROWS, _planar.DIRECT_ROWS + 1])
def test_the_two_paths_agree_at_the_threshold(m):
    A, b = _random_rows(m, 3)
    np.testing.assert_allclose(_planar.vertices_from_hrep(A, b), _kernel_on_all_rows(A, b),
                               atol=1e-9)
