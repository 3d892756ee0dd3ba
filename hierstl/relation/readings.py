"""Arguments common to the checks of Definitions 3.1–3.3 and Theorem 3.1, and the readings.

``disturbance="ball"`` (default, literal): ``∀w : ‖w‖ ≤ w̄`` as in (6) and Def. 3.3, with
``w̄ = max_{w∈W} ‖w‖`` (Assumption 2.1; ``0.2√2`` for the box of Section V). ``"W"``: ``w ∈ W``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hierstl._docstrings import docstring_entries
from hierstl._validation import number_at_least, positive_precision
from hierstl.interface import check_interface_dims
from hierstl.sets import Ball
from hierstl.systems import AbstractSystem, ConcreteSystem

from .reports import tolerance_of

__all__ = [
    "PARAMETER_DOCS",
    "check_triple",
    "check_triple_and_eps",
    "disturbance_set",
    "document_parameters",
    "resolve_w_bar",
]

#: The numpydoc entries the checks share, by name (``Parameters`` entries, and the ``Raises``
#: section of a check whose only refusals are bad arguments): a line ``{name}`` in a check's
#: docstring stands for them (see :func:`document_parameters`), so each is written once.
PARAMETER_DOCS: dict[str, str] = {
    "triple": """concrete : ConcreteSystem
    Σ.
abstract : AbstractSystem
    Σ′ (its ``V`` is ``U′``).
interface : ControlInterface or AffineInterface
    u_v.""",
    "eps": """eps : float
    ε > 0.""",
    "certificate": """V : NormSimulationFunction or callable
    The candidate ``V(x, z)`` (batched).
alpha_lower, alpha_upper, sigma : float, LinearK, KFunction or callable
    ``α̲, ᾱ, σ`` of class K∞ (a number is a slope).
gamma : float
    ``γ > 0``.""",
    "reading": """reading : {"as_written", "lumped"}
    The reading of (6) (see :mod:`hierstl.relation.simulation_function`).""",
    "disturbances": """disturbance : {"ball", "W"}
    ``‖w‖ ≤ w̄`` (literal) or ``w ∈ W``.
w_bar : float, optional
    ``w̄`` (default ``max_{w∈W} ‖w‖``, Assumption 2.1).""",
    "search": """n_starts : int
    Local optimizations of the counterexample search.
seed : int
    Seed of the search.""",
    "raises": """Raises
------
TypeError, ValueError
    For a bad argument: the triple does not fit together, ε is not positive … (the message
    names the argument).""",
}

#: Decorator filling each docstring line ``{name}`` with ``PARAMETER_DOCS[name]``.
document_parameters = docstring_entries(PARAMETER_DOCS)


@document_parameters
def check_triple(concrete: Any, abstract: Any, interface: Any) -> None:
    """Check the types and dimensions of (Σ, Σ′, u_v).

    Parameters
    ----------
    {triple}

    Raises
    ------
    TypeError
        If Σ or Σ′ has the wrong type.
    ValueError
        If the interface does not fit the pair.
    """
    if not isinstance(concrete, ConcreteSystem):
        raise TypeError(f"argument concrete: expected a ConcreteSystem, got {type(concrete)}")
    if not isinstance(abstract, AbstractSystem):
        raise TypeError(f"argument abstract: expected an AbstractSystem, got {type(abstract)}")
    check_interface_dims(interface, concrete, abstract)


@document_parameters
def check_triple_and_eps(concrete: Any, abstract: Any, interface: Any, eps: Any) -> float:
    """:func:`check_triple`, then ``ε > 0``: the arguments every check of Defs. 3.1, 3.3 and
    Theorem 3.1 starts with.

    Parameters
    ----------
    {triple}
    eps : object
        The check's ε as given, refused unless a finite real number > 0.

    Returns
    -------
    float
        ε.

    {raises}
    """
    check_triple(concrete, abstract, interface)
    return positive_precision(eps)


def resolve_w_bar(concrete: ConcreteSystem, w_bar: Any) -> float:
    """The ``w̄`` of a check: Assumption 2.1's smallest value unless a larger one is given.

    Parameters
    ----------
    concrete : ConcreteSystem
        Σ (its ``W``).
    w_bar : float or None
        A given ``w̄`` (None: ``max_{w∈W} ‖w‖``).

    Returns
    -------
    float

    Raises
    ------
    TypeError, ValueError
        If ``w_bar`` is not a finite number > 0, or is one below ``max_{w∈W} ‖w‖``.
    """
    exact = concrete.w_bar
    if w_bar is None:
        return exact
    wb = number_at_least(w_bar, "argument w_bar", 0.0, strict=True)
    if wb < exact - tolerance_of(exact):
        raise ValueError(
            f"argument w_bar: {wb} violates Assumption 2.1, since max_(w∈W) ‖w‖ = {exact:.6g}"
        )
    return wb


def disturbance_set(concrete: ConcreteSystem, disturbance: str, wb: float) -> Any:
    """The disturbances a check quantifies over.

    Parameters
    ----------
    concrete : ConcreteSystem
        Σ (its ``W`` and ``n_w``).
    disturbance : {"ball", "W"}
        The reading: ``‖w‖ ≤ w̄`` or ``w ∈ W``.
    wb : float
        ``w̄``.

    Returns
    -------
    Ball or Polytope

    Raises
    ------
    ValueError
        If ``disturbance`` is neither reading.
    """
    if disturbance == "ball":
        return Ball(np.zeros(concrete.n_w), wb)
    if disturbance == "W":
        return concrete.W
    raise ValueError(f"argument disturbance: expected 'ball' or 'W', got {disturbance!r}")


def reading_note(disturbance: str, wb: float) -> str:
    """The note saying which disturbances a report quantifies over.

    Parameters
    ----------
    disturbance : {"ball", "W"}
        The reading.
    wb : float
        ``w̄``.

    Returns
    -------
    str
    """
    if disturbance == "ball":
        return f"disturbances: all w with ‖w‖ ≤ w̄ = {wb:.6g} (literal reading of (6)/Def. 3.3)"
    return "disturbances: w ∈ W (the set the closed loop sees)"
