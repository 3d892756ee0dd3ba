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

import numpy as np

from hierstl.interface import paper_interface
from hierstl.sets import Ball
from hierstl.stl import parse
from hierstl.systems import AbstractSystem, AffineDynamics, ConcreteSystem

from .ball_recursion import BallTube, always_ball_tube
from .scenario import Scenario

TEXT = "G[5,10] (norm(y) <= 10)"
EPS = 0.5
U_BAR, W_BAR, V_BAR, GAIN, RADIUS = "5.2", "0.2", "3.95", 3, 10
PAPER_CONCRETE = Fraction(10, 3)
PAPER_ABSTRACT = Fraction(269, 60)


def example41_systems() -> tuple[ConcreteSystem, AbstractSystem]:
    """Σ and Σ′ of Example 4.1."""
    A = 3.0 * np.eye(2)
    B = np.eye(2)
    concrete = ConcreteSystem.from_affine(AffineDynamics(A, B), Ball(np.zeros(2), 5.2),
                                          Ball(np.zeros(2), 0.2), 1.0)
    abstract = AbstractSystem.from_affine(AffineDynamics(A, B), Ball(np.zeros(2), 3.95), 1.0)
    return concrete, abstract


def example41() -> Scenario:
    """The Example 4.1 scenario (all paper data; z₀ = 0 for closed-loop runs is ours)."""
    concrete, abstract = example41_systems()
    return Scenario(
        name="example41",
        concrete=concrete,
        abstract=abstract,
        interface=paper_interface(2.5, dim=2),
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
    """The exact (closed-form) sets of Example 4.1 and how they compare with the paper."""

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
        """Relative steps s at which the exact tubes equal the paper's 10/3 and 269/60."""
        return self.concrete.step_matching(PAPER_CONCRETE), self.abstract.step_matching(
            PAPER_ABSTRACT)

    def report(self) -> str:
        """Readable comparison (exact vs paper)."""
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
    """Exact tubes of Example 4.1 by the closed-form ball recursion (over s = 0…10)."""
    conc = always_ball_tube(RADIUS, (5, 10), GAIN, U_BAR, W_BAR)
    abst = always_ball_tube(Fraction(RADIUS) - Fraction(EPS), (5, 10), GAIN, V_BAR, 0)
    return Example41Exact(conc, abst, Fraction(EPS))
