"""The error-feedback gains of hierstl.design (LQR, near-dead-beat placement, the PBH test)."""

import numpy as np
import pytest

from hierstl.design import lqr_gain, placed_gain, unreachable_unstable_mode
from hierstl.errors import NotStabilizableError

DI_A = np.array([[1.0, 1.0], [0.0, 1.0]])
DI_B = np.array([[0.0], [1.0]])


def _radius(A: np.ndarray, B: np.ndarray, K: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A - B @ K))))


@pytest.mark.parametrize("r", [10.0, 1.0, 0.01])
def test_lqr_gain_stabilizes_and_matches_the_riccati_optimum(r: float) -> None:
    K = lqr_gain(DI_A, DI_B, input_weight=r)
    assert _radius(DI_A, DI_B, K) < 1
    # a perturbed gain costs more on the same initial state (LQR is the optimum)
    def cost(G: np.ndarray) -> float:
        x, total = np.array([1.0, -0.5]), 0.0
        for _ in range(400):
            u = -G @ x
            total += float(x @ x + r * u @ u)
            x = DI_A @ x + DI_B @ u
        return total
    assert cost(K) < cost(K * 1.05) and cost(K) < cost(K * 0.95)


def test_placed_gain_puts_the_eigenvalues_near_the_radius() -> None:
    K = placed_gain(DI_A, DI_B, 0.01)
    assert K is not None
    eig = np.sort(np.abs(np.linalg.eigvals(DI_A - DI_B @ K)))
    assert np.allclose(eig, [0.01, 0.015], atol=1e-9)


def test_an_unreachable_unstable_mode_is_named() -> None:
    A, B = np.diag([2.0, 0.5]), np.array([[0.0], [1.0]])
    mode = unreachable_unstable_mode(A, B)
    assert mode is not None
    lam, p = mode
    assert lam == pytest.approx(2.0) and abs(p[1]) < 1e-12
    assert unreachable_unstable_mode(DI_A, DI_B) is None
    assert unreachable_unstable_mode(np.diag([2.0, 0.5]), np.array([[0.0], [1.0]])) is not None
    assert unreachable_unstable_mode(np.diag([0.5, 2.0]), np.array([[0.0], [1.0]])) is None
    with pytest.raises(NotStabilizableError, match="eigenvalue 2"):
        lqr_gain(A, B)
