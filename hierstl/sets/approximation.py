"""Soundness flags carried by every set-valued result of :mod:`hierstl.sets`.

Semantics
---------
Every method computes a mathematically defined set ``op(X₁, …, X_k)`` from *true* operands
``X_j``; the objects we hold are representations ``X̂_j`` flagged ``EXACT`` (``X̂ = X``),
``INNER`` (``X̂ ⊆ X``) or ``OUTER`` (``X̂ ⊇ X``). The flag of a result says how the returned set
relates to ``op(X₁, …, X_k)``. ``UNKNOWN`` means neither inclusion is guaranteed.

Propagation rules (implemented by :func:`combine` and :func:`flip`)
-------------------------------------------------------------------
1. An operation that is *monotone* (⊆-preserving) in an argument passes that argument's flag on
   unchanged: intersection, union, Minkowski sum, affine image, preimage, projection, convex hull,
   bounding box, the first argument of ``⊖`` and of set difference, the target and the input set of
   a controlled predecessor.
2. An operation that is *antitone* in an argument passes the **flipped** flag (INNER ↔ OUTER): the
   subtrahend ``Q`` of ``P ⊖ Q`` and of ``P \\ Q``, the disturbance set ``W`` of a robust
   predecessor (a larger ``W`` gives a smaller set).
3. The operation's own approximation (e.g. a polygon inscribed in a ball, a union ⊖ treated piece
   by piece) is one more flag in the combination.
4. :func:`combine`: all EXACT → EXACT; EXACT is neutral; INNER with INNER → INNER; OUTER with
   OUTER → OUTER; **INNER mixed with OUTER → UNKNOWN**; UNKNOWN absorbs everything. Code that
   needs a guarantee checks :attr:`Approximation.is_inner` / :attr:`Approximation.is_outer` or
   calls :func:`require`.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable

__all__ = ["Approximation", "combine", "flip", "require"]


class Approximation(enum.Enum):
    """How a computed set relates to the set it stands for (see module docstring)."""

    EXACT = "exact"
    INNER = "inner"
    OUTER = "outer"
    UNKNOWN = "unknown"

    @property
    def is_inner(self) -> bool:
        """True when the set is guaranteed to be a subset of the true set (EXACT or INNER)."""
        return self in (Approximation.EXACT, Approximation.INNER)

    @property
    def is_outer(self) -> bool:
        """True when the set is guaranteed to be a superset of the true set (EXACT or OUTER)."""
        return self in (Approximation.EXACT, Approximation.OUTER)

    def flipped(self) -> Approximation:
        """The flag seen through an antitone operation (INNER ↔ OUTER)."""
        return flip(self)


def flip(flag: Approximation) -> Approximation:
    """Swap INNER and OUTER (rule 2: antitone arguments); EXACT and UNKNOWN are unchanged.

    Parameters
    ----------
    flag : Approximation
        A flag.

    Returns
    -------
    Approximation
        INNER ↔ OUTER swapped.
    """
    if flag is Approximation.INNER:
        return Approximation.OUTER
    if flag is Approximation.OUTER:
        return Approximation.INNER
    return flag


def combine(*flags: Approximation | Iterable[Approximation]) -> Approximation:
    """Combine flags by rule 4 of the module docstring.

    Parameters
    ----------
    *flags
        Flags, or iterables of flags.

    Returns
    -------
    Approximation
        EXACT if every flag is EXACT (or none given); INNER/OUTER if every non-exact flag agrees;
        UNKNOWN if INNER and OUTER are mixed or any flag is UNKNOWN.
    """
    seen: set[Approximation] = set()
    for f in flags:
        if isinstance(f, Approximation):
            seen.add(f)
        else:
            for g in f:
                if not isinstance(g, Approximation):
                    raise TypeError(f"combine: expected Approximation flags, got {g!r}")
                seen.add(g)
    seen.discard(Approximation.EXACT)
    if not seen:
        return Approximation.EXACT
    if len(seen) == 1:
        return seen.pop()
    return Approximation.UNKNOWN


def require(flag: Approximation, needed: Approximation, what: str = "set") -> None:
    """Raise ``ValueError`` unless ``flag`` guarantees ``needed`` (INNER, OUTER or EXACT).

    Parameters
    ----------
    flag
        The flag of a computed set.
    needed
        ``INNER`` accepts EXACT/INNER, ``OUTER`` accepts EXACT/OUTER, ``EXACT`` only EXACT.
    what
        Name of the set, used in the error message.
    """
    ok = {
        Approximation.EXACT: flag is Approximation.EXACT,
        Approximation.INNER: flag.is_inner,
        Approximation.OUTER: flag.is_outer,
    }.get(needed)
    if ok is None:
        raise ValueError(f"require: cannot require {needed.name}")
    if not ok:
        raise ValueError(f"{what} is flagged {flag.name}, but a {needed.name} set is required")
