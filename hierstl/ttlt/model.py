"""The model of backward reachability (data of Pre, used by every tTLT construction).

x⁺ = A x + B u + E w + c + p(x), y = C x; the predecessor operator of :mod:`hierstl.sets`
(Pre(Ω) = {x : ∃u ∈ U ∀w ∈ W : f(x, u, w) ∈ Ω}, ``docs/ttlt.md``) is built from it.
For the abstract system Σ′ of (3) W = {0} and p = 0; for the concrete Σ of (1) p(x) is bounded
and treated as an extra disturbance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl.errors import ArgumentError, ArgumentTypeError
from hierstl.sets import (
    Ball,
    Polytope,
)
from hierstl.sets.affine import AffineDynamics, AffineRecordView

__all__ = ["BackwardModel"]


@dataclass(frozen=True, eq=False)
class BackwardModel(AffineRecordView):
    """The data of backward reachability: x⁺ = A x + B u + E w + c + p(x), y = C x.

    The matrices are the one affine record (:class:`hierstl.sets.affine.AffineDynamics`,
    validated there); the model adds the sets, the sampling and the kind.

    Parameters
    ----------
    dynamics : AffineDynamics
        ``A, B, E, c, C``. A record with a nonlinearity ``p`` is kept as its affine part
        (:meth:`~hierstl.sets.affine.AffineDynamics.without_nonlinearity`) and its bound as
        ``nonlinearity_bound``.
    U : Polytope or Ball
        Input set.
    W : Polytope, Ball or None
        Disturbance set or ``None`` (deterministic).
    nonlinearity_bound : Polytope or None
        Polytope containing p(x) for every x, or ``None`` (default: the record's own bound).
    sampling_period : float
        τ_{k+1} − τ_k (windows are converted to steps with it).
    kind : str
        ``"abstract"`` or ``"concrete"`` (for display and the guarantee text).

    Raises
    ------
    TypeError
        If ``dynamics`` is not an :class:`~hierstl.sets.affine.AffineDynamics`.
    ValueError
        If ``U`` does not match ``B``, the bound is given twice, the sampling period is not
        positive or ``kind`` is unknown.
    """

    dynamics: AffineDynamics
    U: Polytope | Ball
    W: Polytope | Ball | None = None
    nonlinearity_bound: Polytope | None = None
    sampling_period: float = 1.0
    kind: str = "abstract"

    def __post_init__(self) -> None:
        dyn = self.dynamics
        if not isinstance(dyn, AffineDynamics):
            raise ArgumentTypeError(f"BackwardModel: dynamics must be an AffineDynamics, got "
                                    f"{type(dyn).__name__}")
        if dyn.nonlinearity is not None:
            if self.nonlinearity_bound is not None:
                raise ArgumentError("BackwardModel: nonlinearity_bound given twice (the "
                                    "dynamics carry one)")
            object.__setattr__(self, "nonlinearity_bound", dyn.nonlinearity_bound)
            object.__setattr__(self, "dynamics", dyn.without_nonlinearity())
        period = float(self.sampling_period)
        if not (math.isfinite(period) and period > 0):
            raise ArgumentError(f"BackwardModel: sampling_period must be > 0, got {period}")
        if self.kind not in ("abstract", "concrete"):
            raise ArgumentError("BackwardModel: kind must be 'abstract' or 'concrete'")
        if self.U.dim != dyn.n_u:
            raise ArgumentError(f"BackwardModel: U has dimension {self.U.dim}, B has {dyn.n_u} "
                                "columns")
        object.__setattr__(self, "sampling_period", period)

    def predecessor(self, ball_facets: int = 64, *, with_nonlinearity: bool = True) -> Any:
        """The set layer's Pre for this model (:class:`hierstl.sets.Predecessor`).

        Parameters
        ----------
        ball_facets : int, optional
            Facets of the inscribed polygon replacing a ball ``U``.
        with_nonlinearity : bool, optional
            Treat ``p(x) ∈ nonlinearity_bound`` as a disturbance (``False``: leave it out, for a
            controller that compensates p itself).

        Returns
        -------
        hierstl.sets.Predecessor
            Pre(Ω) = {x : ∃u ∈ U ∀w ∈ W (∀p ∈ P): A x + B u + E w + c + p ∈ Ω}.
        """
        from hierstl.sets import Predecessor

        return Predecessor(self.dynamics, self.U, self.W,
                           self.nonlinearity_bound if with_nonlinearity else None, ball_facets)

    @property
    def robust(self) -> bool:
        """Whether a disturbance or nonlinearity enters the predecessor."""
        return self.W is not None or self.nonlinearity_bound is not None

    @classmethod
    def from_abstract(cls, abstract: Any) -> BackwardModel:
        """From :class:`hierstl.systems.AbstractSystem` (needs its ``affine`` dynamics).

        Parameters
        ----------
        abstract : AbstractSystem
            The abstract system Σ′ with affine dynamics z⁺ = A z + B v + c.

        Returns
        -------
        BackwardModel

        Raises
        ------
        TypeError
            If the system has no affine dynamics or has a nonlinearity.
        ValueError
            If its sampling is not uniform.
        """
        dyn = _affine_of(abstract, "abstract", "AbstractSystem", "z⁺ = A z + B v + c")
        if dyn.nonlinearity is not None:
            raise TypeError("construct: an abstract system must be deterministic and affine")
        period = _uniform_period(abstract.sampling_period)
        return cls(dyn, abstract.V, None, None, period, "abstract")

    @classmethod
    def from_concrete(cls, concrete: Any) -> BackwardModel:
        """From :class:`hierstl.systems.ConcreteSystem` (affine part; p(x) as disturbance).

        Parameters
        ----------
        concrete : ConcreteSystem
            The concrete system Σ with affine dynamics x⁺ = A x + B u + E w + c + p(x).

        Returns
        -------
        BackwardModel

        Raises
        ------
        TypeError
            If the system has no affine dynamics or its nonlinearity bound is not a Polytope.
        ValueError
            If its sampling is not uniform.
        """
        dyn = _affine_of(concrete, "concrete", "ConcreteSystem",
                         "x⁺ = A x + B u + E w + c + p(x)")
        bound = dyn.nonlinearity_bound
        if bound is not None and not isinstance(bound, Polytope):
            raise TypeError("construct: the nonlinearity bound must be a Polytope")
        period = _uniform_period(concrete.sampling_period)
        return cls(dyn, concrete.U, concrete.W, None, period, "concrete")


def _affine_of(system: Any, kind: str, class_name: str, equation: str) -> Any:
    """The affine dynamics record of an abstract/concrete system, or the refusal naming how to
    give it one."""
    dyn = getattr(system, "affine", None)
    if dyn is None:
        raise TypeError(f"construct: the {kind} system has no affine dynamics ({class_name}."
                        f"from_affine); the set-based construction needs {equation}")
    return dyn


def _uniform_period(sampling: Any) -> float:
    if np.ndim(sampling) == 0:
        return float(sampling)
    t = np.asarray(sampling, float)
    d = np.diff(t)
    if d.size == 0 or np.max(np.abs(d - d[0])) > 1e-9 * abs(d[0]):
        raise ValueError("construct: the tTLT construction needs uniform sampling (τ_k = τ·k)")
    return float(d[0])

