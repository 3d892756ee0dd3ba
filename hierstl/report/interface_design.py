"""Interface design in numbers: the relation chapter's design table, the U′/ε trade-off curve and
the Monte Carlo check of a designed relation (cvxpy/Clarabel designs of :mod:`hierstl.design`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl._validation import positive_precision

from .book_table import Table

__all__ = ["InputSetTradeoff", "design_table", "input_set_tradeoff", "relation_monte_carlo"]

# --------------------------------------------------------------------------------------------
# recomputations of the chapters
# --------------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------------
# interface design: the relation chapter's table and trade-off curve
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class InputSetTradeoff:
    """Largest admissible ``U′`` size against ε, for the designed gain and a fixed one.

    ``fixed`` is ``nan`` where the fixed gain's relation fails (ε below its smallest invariant ε)
    or no ``U′`` is admissible.

    Attributes
    ----------
    eps : numpy.ndarray
        The precisions ε of the grid.
    designed : numpy.ndarray
        Largest ``U′`` size at each ε with the designed gain (SDP).
    fixed : numpy.ndarray
        Largest ``U′`` size at each ε with the interface's fixed gain (``nan``: none).
    fixed_min_eps : float
        The smallest ε for which the fixed gain's relation holds.
    size_name : str
        ``"radius"`` (ball ``U′``) or ``"half-width"`` (box ``U′``).
    """

    eps: np.ndarray
    designed: np.ndarray
    fixed: np.ndarray
    fixed_min_eps: float
    size_name: str


def input_set_tradeoff(concrete: Any, abstract: Any, interface: Any, eps_grid: Sequence[float],
                       *, kind: str) -> InputSetTradeoff:
    """Solve the interface design at every ε of ``eps_grid`` (one compiled SDP, re-solved) and
    the exact largest ``U′`` of the given interface's gain (:func:`hierstl.design.max_input_set`).

    Parameters
    ----------
    concrete, abstract, interface
        The systems and the (fixed-gain) interface.
    eps_grid
        Precisions ε > 0.
    kind
        ``"ball"`` or ``"box"`` (shape of ``U′``).
    """
    from hierstl.design import DesignProblem, max_input_set, min_epsilon_for_interface

    grid = np.asarray(eps_grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or (grid <= 0).any():
        raise ValueError(f"eps_grid: expected precisions > 0, got {eps_grid!r}")
    problem = DesignProblem(concrete, abstract, kind=kind)
    designed = np.array([problem.solve(e).size for e in grid])
    e_min = min_epsilon_for_interface(concrete, abstract, interface)[0].value
    fixed = np.array([max_input_set(concrete, abstract, interface, e, kind=kind).value
                      if e >= e_min else np.nan for e in grid], dtype=float)
    fixed[fixed < 0] = np.nan
    return InputSetTradeoff(grid, designed, fixed, float(e_min),
                            "radius" if kind == "ball" else "half-width")


def design_table(cases: Mapping[str, tuple[Any, Any, Any, float, str]]) -> Table:
    """For each ``name -> (concrete, abstract, interface, ε, kind)``: the paper's gain (smallest ε,
    largest ``U′`` at ε) beside the designed gain (largest ``U′`` at ε, certified by
    :func:`hierstl.relation.check_relation`; smallest ε over all gains).

    Parameters
    ----------
    cases : Mapping of str to tuple
        ``name -> (concrete, abstract, interface, ε, kind)`` with ``kind`` ``"ball"`` or
        ``"box"`` (shape of ``U′``).

    Returns
    -------
    Table
        One row per case.
    """
    from hierstl.design import (
        design_interface,
        design_min_epsilon,
        max_input_set,
        min_epsilon_for_interface,
    )
    from hierstl.relation import check_relation
    from hierstl.systems import AbstractSystem

    rows = []
    for name, (c, a, i, eps, kind) in cases.items():
        e_exact = min_epsilon_for_interface(c, a, i)[0].value
        s_paper = max_input_set(c, a, i, eps, kind=kind).value
        des = design_interface(c, a, eps, kind=kind)
        certified = check_relation(c, AbstractSystem.from_affine(a.affine, des.U_prime),
                                   des.interface, eps)
        dmin = design_min_epsilon(c, a, kind=kind)
        rows.append((name, f"{eps:g}", f"{e_exact:.6f}", f"{s_paper:.6f}", f"{des.size:.4f}",
                     certified.verdict.name, f"{dmin.eps:.4f}"))
    return Table(("", "ε", "paper's K: smallest ε", "paper's K: largest U′ at ε",
                  "designed K: largest U′ (SDP, 4 dec.)", "designed: relation",
                  "smallest ε over all K"), rows)


def relation_monte_carlo(concrete: Any, abstract: Any, interface: Any, eps: float, *,
                         v_bar: float, n_runs: int = 100, n_steps: int = 60, seed: int = 0
                         ) -> Any:
    """Closed loops of the interface with inputs and disturbances at extreme points (not a proof).

    Abstract inputs are random vertices of the box ``[−v̄, v̄]²``, initial abstract states
    uniform in ``[−1, 1]²`` and initial errors on the boundary of the ε-set; disturbances are
    random vertices of ``W``. Returns the closed loop of
    :func:`hierstl.interface.simulate_closed_loop`.

    Parameters
    ----------
    concrete : ConcreteSystem
        The concrete system Σ.
    abstract : AbstractSystem
        The abstract system Σ′.
    interface : AffineInterface
        The interface to simulate.
    eps : float
        The precision ε (distance of the initial errors).
    v_bar : float
        Half-width of the box of abstract inputs.
    n_runs : int, default 100
        Number of closed loops.
    n_steps : int, default 60
        Steps of each closed loop.
    seed : int, default 0
        Seed of the random inputs, initial states and disturbances.

    Returns
    -------
    object
        The result of :func:`hierstl.interface.simulate_closed_loop`.

    Raises
    ------
    ValueError
        If ``eps`` is not a finite positive precision.
    """
    from hierstl.interface import simulate_closed_loop

    eps = positive_precision(eps)
    rng = np.random.default_rng(seed)
    v = rng.choice([-v_bar, v_bar], size=(n_runs, n_steps, 2))
    z0 = rng.uniform(-1, 1, (n_runs, 2))
    d = rng.standard_normal((n_runs, 2))
    x0 = z0 + eps * d / np.linalg.norm(d, axis=1, keepdims=True)
    return simulate_closed_loop(concrete, abstract, interface, x0, z0, v,
                                disturbances="extreme", seed=seed)
