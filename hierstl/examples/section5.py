"""The Section V scenario: Σ₁, Σ′₁, the interface, ε = 0.6, U′ and φ, plus our workspace.

Paper data (Section V): x⁺ = [[1, 0.01], [0, 1]] x + 0.5 u + 0.1 sin(x) + w, y = x,
U = [−3.5, 3.5]², W = [−0.2, 0.2]², τ = 0.5 s; z⁺ = [[1, 0.01], [0, 1]] z + 0.5 v, q = z,
U′ = [−2.2, 2.2]²; u = v − [[2, 0.01], [0.01, 2]](x − z); ε = 0.6;
φ = G_[0,∞)(X ∧ ¬O) ∧ F_[0,35] G_[0,5] S₁ ∧ F_[50,75] S₂, 80 s shown (161 samples).

Ours (the paper gives no coordinates, initial state or choice rule): the workspace
X = [0, 20] × [0, 12], obstacle O = [8, 12] × [4, 8], targets S₁ = [16.75, 18.25] × [1.25, 2.75]
and S₂ = [6.5, 8.5] × [9, 11], z₀ = x₀ = (2, 2), and the goal-directed choice rule cruising at
0.25 output units per step (0.5 units/s) toward the Chebyshev centre of the current target. We
chose them once so that the timing resembles Fig. 2 (outputs reach S₁ at about 29.5–30.5 s,
stay ≥ 5 s, reach S₂ at about 67–68 s) and keep them fixed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hierstl._validation import readonly
from hierstl.interface import AffineInterface, paper_interface
from hierstl.sets import Polytope
from hierstl.sets.affine import AffineDynamics
from hierstl.stl import parse
from hierstl.systems import AbstractSystem, ConcreteSystem

from .scenario import Scenario

__all__ = [
    "CRUISE",
    "EPS",
    "K",
    "LAYOUT",
    "SECTION5_A",
    "SECTION5_K",
    "TEXT",
    "Z0",
    "on_section5_task",
    "section5",
    "section5_regions",
    "section5_systems",
]

#: Section V's drift matrix and the paper's interface gain.
SECTION5_A = readonly(np.array([[1.0, 0.01], [0.0, 1.0]]))
SECTION5_K = readonly(np.array([[2.0, 0.01], [0.01, 2.0]]))
K = SECTION5_K
EPS = 0.6
TEXT = "G[0,inf)(X & !O) & F[0,35] G[0,5] S1 & F[50,75] S2"

#: Our workspace geometry (not in the paper; see the module docstring).
LAYOUT = {
    "X": ((0.0, 0.0), (20.0, 12.0)),
    "O": ((8.0, 4.0), (12.0, 8.0)),
    "S1": ((16.75, 1.25), (18.25, 2.75)),
    "S2": ((6.5, 9.0), (8.5, 11.0)),
}
Z0 = (2.0, 2.0)
CRUISE = 0.25


def _section5_p(x: np.ndarray) -> np.ndarray:
    return 0.1 * np.sin(x)


def section5_systems(
    K: Any = None, u_prime_half_width: float = 2.2
) -> tuple[ConcreteSystem, AbstractSystem, AffineInterface]:
    """Σ₁, Σ′₁ and the interface of Section V.

    ``x⁺ = [[1, .01], [0, 1]] x + 0.5 u + 0.1 sin(x) + w``, ``U = [−3.5, 3.5]²``,
    ``W = [−0.2, 0.2]²``, ``τ = 0.5 s``; ``Σ′₁: z⁺ = A z + 0.5 v``, ``U′ = [−h, h]²``,
    ``u = v − K (x − z)``.

    Parameters
    ----------
    K : (2, 2) array, optional
        The interface gain; default the paper's ``[[2, .01], [.01, 2]]``.
    u_prime_half_width : float
        ``h``, the half-width of the box ``U′`` (the paper: 2.2).

    Returns
    -------
    concrete : ConcreteSystem
    abstract : AbstractSystem
    interface : AffineInterface
    """
    B = 0.5 * np.eye(2)
    dyn = AffineDynamics(A=SECTION5_A, B=B, nonlinearity=_section5_p,
                         nonlinearity_bound=Polytope.box([-0.1, -0.1], [0.1, 0.1]))
    con = ConcreteSystem.from_affine(dyn, Polytope.box([-3.5, -3.5], [3.5, 3.5]),
                                     Polytope.box([-0.2, -0.2], [0.2, 0.2]), 0.5)
    h = float(u_prime_half_width)
    abs_ = AbstractSystem.from_affine(AffineDynamics(A=SECTION5_A, B=B),
                                      Polytope.box([-h, -h], [h, h]), 0.5)
    return con, abs_, paper_interface(SECTION5_K if K is None else K)


def section5_regions() -> dict[str, Polytope]:
    """X, O, S1, S2 as polytopes (our layout).

    Returns
    -------
    dict of str to Polytope
        The workspace, the obstacle and the two targets.
    """
    return {k: Polytope.box(lo, hi) for k, (lo, hi) in LAYOUT.items()}


def section5() -> Scenario:
    """The Section V scenario (paper data + our fixed workspace, see module docstring).

    Returns
    -------
    Scenario
        Σ₁, Σ′₁, u_v, ε = 0.6, φ and our workspace, z₀ and choice rule.
    """
    concrete, abstract, interface = section5_systems()
    regions = section5_regions()
    phi = parse(TEXT, predicates=regions)
    return Scenario(
        name="section5",
        concrete=concrete,
        abstract=abstract,
        interface=interface,
        eps=EPS,
        formula=phi,
        text=TEXT,
        regions=regions,
        targets=("S1", "S2"),
        z0=np.array(Z0),
        n_steps=160,
        rule="goal",
        gain=1.0,
        max_step=CRUISE,
        provenance=(
            "paper: Σ₁, Σ′₁, U, W, U′, τ = 0.5 s, u_v, ε = 0.6, φ, 80 s horizon, 100 runs",
            "ours: X = [0,20]×[0,12], O = [8,12]×[4,8], S₁ = [16.75,18.25]×[1.25,2.75], "
            "S₂ = [6.5,8.5]×[9,11], z₀ = x₀ = (2,2), goal rule at 0.25 units/step",
        ),
    )


def on_section5_task(
    name: str, concrete: Any, abstract: Any, interface: Any, eps: float, ours: str
) -> Scenario:
    """Other systems on the Section V task: its workspace, formula, z₀ and choice rule.

    Parameters
    ----------
    name : str
        The scenario's name.
    concrete, abstract : systems
        Σ and Σ′ (planar outputs).
    interface : ControlInterface or AffineInterface
        u_v.
    eps : float
        The certified precision ε.
    ours : str
        The provenance line of the systems (what is ours).

    Returns
    -------
    Scenario
    """
    base = section5()
    return Scenario(
        name=name, concrete=concrete, abstract=abstract, interface=interface, eps=eps,
        formula=parse(TEXT, predicates=base.regions), text=TEXT, regions=base.regions,
        targets=base.targets, z0=np.asarray(base.z0, dtype=float), n_steps=base.n_steps,
        rule=base.rule, gain=base.gain, max_step=base.max_step,
        provenance=(ours, "reused: the Section V workspace, formula, z0 and choice rule "
                          "(hierstl.examples.section5)"),
    )
