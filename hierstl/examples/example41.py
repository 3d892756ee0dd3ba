"""Example 4.1: satisfiable sets of the direct and the hierarchical approach.

Paper data: Σ: x⁺ = 3x + u + w, y = x ∈ ℝ², ‖u‖ ≤ 5.2, ‖w‖ ≤ 0.2; Σ′: z⁺ = 3z + v, ‖v‖ ≤ 3.95;
u = v − 2.5(x − z); ε = 0.5; φ = G_[5,10](10 − ‖y‖ ≥ 0), τ_k = k. The paper states
S^Σ_φ = B(10/3) and S^{Σ′}_{φ^ε} = B(269/60), hence {x₀ : (x₀, z₀) ∈ X₀, z₀ ∈ S^{Σ′}} ⊃ S^Σ_φ.

We compute both sets twice: exactly with the closed-form ball recursion
(:mod:`hierstl.examples.ball_recursion`, rational arithmetic) and with the general tTLT
construction (polygonal inner approximations of the balls, flagged INNER, with the bound).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from hierstl.interface import AffineInterface, paper_interface
from hierstl.sets import Ball
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import parse
from hierstl.systems import AbstractSystem, ConcreteSystem

from .ball_recursion import BallTube, Number, always_ball_tube
from .scenario import Scenario

__all__ = [
    "EPS",
    "EpsilonSweepRow",
    "Example41Exact",
    "PAPER_ABSTRACT",
    "PAPER_CONCRETE",
    "TEXT",
    "example41",
    "example41_epsilon_sweep",
    "example41_exact",
    "example41_systems",
]

TEXT = "G[5,10] (norm(y) <= 10)"
EPS = 0.5
U_BAR, W_BAR, V_BAR, GAIN, RADIUS = "5.2", "0.2", "3.95", 3, 10
PAPER_CONCRETE = Fraction(10, 3)
PAPER_ABSTRACT = Fraction(269, 60)


def example41_systems(
    K: Any = 2.5, u_prime_radius: float = 3.95
) -> tuple[ConcreteSystem, AbstractSystem, AffineInterface]:
    """Σ, Σ′ and the interface of Example 4.1.

    ``x⁺ = 3x + u + w`` in ``R²``, ``U = {‖u‖ ≤ 5.2}``, ``W = {‖w‖ ≤ 0.2}``, ``Σ′: z⁺ = 3z + v``,
    ``U′ = {‖v‖ ≤ r}``, ``u = v − K(x − z)``, ``τ_k = k``.

    Parameters
    ----------
    K : float or (2, 2) array
        The interface gain (the paper: 2.5).
    u_prime_radius : float
        ``r``, the radius of ``U′`` (the paper: 3.95).

    Returns
    -------
    concrete : ConcreteSystem
    abstract : AbstractSystem
    interface : AffineInterface
    """
    I2 = np.eye(2)
    con = ConcreteSystem.from_affine(AffineDynamics(A=3 * I2, B=I2), Ball(np.zeros(2), 5.2),
                                     Ball(np.zeros(2), 0.2), 1.0)
    abs_ = AbstractSystem.from_affine(AffineDynamics(A=3 * I2, B=I2),
                                      Ball(np.zeros(2), float(u_prime_radius)), 1.0)
    return con, abs_, paper_interface(K, 2)


def example41() -> Scenario:
    """The Example 4.1 scenario (all paper data; z₀ = 0 for closed-loop runs is ours).

    Returns
    -------
    Scenario
    """
    concrete, abstract, interface = example41_systems()
    return Scenario(
        name="example41",
        concrete=concrete,
        abstract=abstract,
        interface=interface,
        eps=EPS,
        formula=parse(TEXT),
        text=TEXT,
        regions={},
        targets=(),
        z0=np.zeros(2),
        n_steps=10,
        rule="least_norm",
        provenance=("paper: Σ, Σ′, U, W, U′, u_v, ε = 0.5, φ, τ_k = k",
                    "ours: z₀ = x₀ = 0 for closed-loop runs, least-norm choice rule"),
    )


@dataclass(frozen=True)
class Example41Exact:
    """The exact (closed-form) sets of Example 4.1 and how they compare with the paper.

    Parameters
    ----------
    concrete : BallTube
        The tube of φ on Σ.
    abstract : BallTube
        The tube of φ^ε on Σ′.
    eps : Fraction
        ε.
    """

    concrete: BallTube
    abstract: BallTube
    eps: Fraction

    @property
    def direct_radius(self) -> Fraction:
        """Radius of S^Σ_φ (exact)."""
        return self.concrete.satisfiable_radius

    @property
    def abstract_radius(self) -> Fraction:
        """Radius of S^{Σ′}_{φ^ε} (exact)."""
        return self.abstract.satisfiable_radius

    @property
    def hierarchical_radius(self) -> Fraction:
        """Radius of {x₀ : ∃z₀ ∈ S^{Σ′}, ‖x₀ − z₀‖ ≤ ε} = S^{Σ′} ⊕ B_ε (exact)."""
        return self.abstract_radius + self.eps

    @property
    def hierarchical_larger(self) -> bool:
        """Whether the hierarchical initial set strictly contains S^Σ_φ (the paper's claim)."""
        return self.hierarchical_radius > self.direct_radius

    def paper_steps(self) -> tuple[int | None, int | None]:
        """Relative steps s at which the exact tubes equal the paper's 10/3 and 269/60.

        Returns
        -------
        tuple of (int or None)
        """
        return self.concrete.step_matching(PAPER_CONCRETE), self.abstract.step_matching(
            PAPER_ABSTRACT)

    def report(self) -> str:
        """Readable comparison (exact vs paper).

        Returns
        -------
        str
        """
        sc, sa = self.paper_steps()
        lines = [
            f"S^Σ_φ       exact radius {self.direct_radius} ≈ {float(self.direct_radius):.6f}; "
            f"paper 10/3 ≈ {float(PAPER_CONCRETE):.6f} (= our tube at s = {sc})",
            f"S^Σ′_φ^ε    exact radius {self.abstract_radius} ≈ "
            f"{float(self.abstract_radius):.6f}; paper 269/60 ≈ {float(PAPER_ABSTRACT):.6f} "
            f"(= our tube at s = {sa})",
            f"hierarchical initial set radius r′ + ε ≈ {float(self.hierarchical_radius):.6f} vs "
            f"direct {float(self.direct_radius):.6f}: hierarchical larger: "
            f"{self.hierarchical_larger}",
        ]
        return "\n".join(lines)


def example41_exact() -> Example41Exact:
    """Exact tubes of Example 4.1 by the closed-form ball recursion (over s = 0…10).

    Returns
    -------
    Example41Exact
    """
    conc = always_ball_tube(RADIUS, (5, 10), GAIN, U_BAR, W_BAR)
    abst = always_ball_tube(Fraction(RADIUS) - Fraction(EPS), (5, 10), GAIN, V_BAR, 0)
    return Example41Exact(conc, abst, Fraction(EPS))


@dataclass(frozen=True)
class EpsilonSweepRow:
    """One precision ε of the Example 4.1 sweep (exact rational arithmetic).

    For the interface ``u = v − K(x − z)`` the error obeys ``e⁺ = (3 − K)e + w``, so with
    ``V = ‖x − z‖`` inequality (6) holds with ``γ = 1 − |3 − K|`` and ``σ = id``; the one-step
    relation (Def. 3.3 (ii)) holds iff ``|3 − K|ε + w̄ ≤ ε``, Theorem 3.1 (i) is ``w̄ < ε`` and (7)
    reads ``1 − (ε − w̄)/ε ≤ γ ≤ 1``. The largest admissible ``U′`` (Def. 3.1) is the ball of
    radius ``ū − Kε``.

    Parameters
    ----------
    eps : Fraction
        ε.
    gain : Fraction
        The gain ``K`` of the row.
    v_bar : Fraction
        Radius of the largest admissible ``U′``.
    relation_holds : bool
        Def. 3.3 (ii) at this ε.
    theorem31_holds : bool
        Theorem 3.1's conditions at this ε.
    abstract_radius : Fraction or None
        Radius of S^{Σ′}_{φ^ε} (None: empty).
    hierarchical_radius : Fraction or None
        Radius of S^{Σ′}_{φ^ε} ⊕ B_ε (None: empty or no relation).
    direct_radius : Fraction
        Radius of S^Σ_φ.
    """

    eps: Fraction
    gain: Fraction
    v_bar: Fraction
    relation_holds: bool
    theorem31_holds: bool
    abstract_radius: Fraction | None
    hierarchical_radius: Fraction | None
    direct_radius: Fraction

    @property
    def hierarchical_larger(self) -> bool:
        """Whether S^{Σ′}_{φ^ε} ⊕ B_ε strictly contains S^Σ_φ at this ε."""
        return self.hierarchical_radius is not None and self.hierarchical_radius > \
            self.direct_radius


def _example41_row(eps: Fraction, gain: Fraction, direct: Fraction) -> EpsilonSweepRow:
    u_bar, w_bar, a = Fraction(U_BAR), Fraction(W_BAR), Fraction(GAIN)
    rate = abs(a - gain)
    gamma = 1 - rate
    v_bar = u_bar - gain * eps
    relation = rate * eps + w_bar <= eps and v_bar >= 0
    theorem = w_bar < eps and 1 - (eps - w_bar) / eps <= gamma <= 1 and v_bar >= 0
    abstract = hierarchical = None
    if relation and Fraction(RADIUS) - eps >= 0:
        tube = always_ball_tube(Fraction(RADIUS) - eps, (5, 10), GAIN, v_bar, 0)
        abstract = tube.satisfiable_radius
        hierarchical = abstract + eps
    return EpsilonSweepRow(eps, gain, v_bar, relation, theorem, abstract, hierarchical, direct)


def _decimal_fraction(value: Number) -> Fraction:
    """Exact fraction of a number as written (a float by its shortest decimal text: 0.1 → 1/10)."""
    return Fraction(str(value)) if isinstance(value, float) else Fraction(value)


def example41_epsilon_sweep(
    eps_values, gain: Number | None = Fraction(5, 2)
) -> tuple[EpsilonSweepRow, ...]:
    """Sweep the precision ε of Example 4.1 (exact closed forms, rational arithmetic).

    Parameters
    ----------
    eps_values
        Precisions ε > 0 (converted to exact fractions from their decimal text).
    gain
        The scalar gain K of ``u = v − K(x − z)``; the paper's is 5/2. ``None`` picks, for each ε,
        the gain that admits the largest ``U′`` while keeping the relation:
        ``K = 2 + w̄/ε`` (smallest K with ``|3 − K|ε + w̄ ≤ ε``), so ``ū′ = 5 − 2ε``.

    Returns
    -------
    tuple of EpsilonSweepRow
        One row per ε; ``abstract_radius``/``hierarchical_radius`` are ``None`` where the
        relation fails (the hierarchy then gives no guarantee).
    """
    direct = example41_exact().direct_radius
    rows = []
    for value in eps_values:
        eps = _decimal_fraction(value)
        if eps <= 0:
            raise ValueError(f"eps_values: every ε must be > 0, got {value!r}")
        if gain is None:
            if eps <= Fraction(W_BAR):
                raise ValueError(f"eps_values: no gain keeps the relation for ε = {value!r} ≤ w̄")
            k = 2 + Fraction(W_BAR) / eps
        else:
            k = _decimal_fraction(gain)
        rows.append(_example41_row(eps, k, direct))
    return tuple(rows)
