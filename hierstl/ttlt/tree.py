"""The tube-based temporal logic tree (tTLT), Definition 2.3 of the paper.

A tTLT alternates *tube* nodes (:class:`Tube`: a set for every time step) and *operator* nodes
(:class:`Operator`: ∧, ∨, U_I, F_I, G_I). The root and the leaves are tubes, a non-leaf tube has
exactly one operator child, and the children of an operator are tubes. The tree is immutable.

Time bases
----------
Every tube says how its index is read (:attr:`Tube.time_base`):

* ``"absolute"`` — ``tube.at(k)`` is the set at absolute step k. Tubes of root-level conjuncts
  are absolute, since the root is activated at k = 0.
* ``"relative"`` — the tube of an operand that is *activated* during its parent's window (the
  G in F_I G_J ψ). ``tube.at(s, activation=k_a)`` is its set s steps after activation at the
  absolute step k_a. Such a tube may hold one sequence per activation step
  (:attr:`Tube.by_activation`), because our construction makes it end in the tube of the next
  task at the absolute time it ends (see :mod:`hierstl.ttlt.construct`).
* ``constant`` tubes (leaves, invariant sets) hold one set valid at every step.

Tube sets
---------
A tube's set is always one type, a :class:`~hierstl.sets.PolytopeUnion` of the state dimension,
with no sentinels: the whole space (no constraint) is the union of the one polytope without rows
(:func:`whole_space`, tested by :func:`is_whole_space`) and "no set stored at this step" is the
empty union (:func:`empty_set`). :class:`Tube` converts what it is given (a ``Polytope``, or
``None`` for the whole space) with :func:`tube_set` once, at construction.
"""

from __future__ import annotations

import enum
import functools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from hierstl.sets import Approximation, Polytope, PolytopeUnion

__all__ = ["TTLT", "Operator", "OperatorKind", "Tube", "empty_set", "is_whole_space",
           "piece_count", "tube_set", "whole_space"]


@functools.lru_cache(maxsize=16)
def whole_space(dim: int) -> PolytopeUnion:
    """The whole space ℝ^dim as a tube set (one polytope without rows; one object per dim).

    Parameters
    ----------
    dim : int
        The state dimension.

    Returns
    -------
    PolytopeUnion
    """
    return PolytopeUnion((Polytope.full(dim),), dim)


@functools.lru_cache(maxsize=16)
def empty_set(dim: int) -> PolytopeUnion:
    """The empty set as a tube set: the union of no pieces in ``dim`` dimensions (one object
    per ``dim``), what :meth:`Tube.at` returns outside the stored steps."""
    return PolytopeUnion((), dim)


def is_whole_space(s: Any) -> bool:
    """Whether a tube set is the whole space (a piece without rows).

    Parameters
    ----------
    s : PolytopeUnion
        A tube set.

    Returns
    -------
    bool
    """
    return isinstance(s, PolytopeUnion) and any(p.A.shape[0] == 0 for p in s.pieces)


def tube_set(s: Any, dim: int) -> PolytopeUnion:
    """``s`` as a tube set: a union unchanged, a polytope as a one-piece union, ``None`` (no
    constraint) as :func:`whole_space`.

    Parameters
    ----------
    s : PolytopeUnion, Polytope or None
        The set.
    dim : int
        The state dimension.

    Returns
    -------
    PolytopeUnion

    Raises
    ------
    TypeError
        For anything else.
    """
    if isinstance(s, PolytopeUnion):
        return s
    if isinstance(s, Polytope):
        return PolytopeUnion((s,), s.dim, s.approximation)
    if s is None:
        return whole_space(dim)
    raise TypeError(f"a tube set is a PolytopeUnion (or a Polytope, or None for the whole "
                    f"space), got {type(s).__name__}")


class OperatorKind(enum.Enum):
    """The operator nodes of Definition 2.3."""

    AND = "∧"
    OR = "∨"
    UNTIL = "U"
    EVENTUALLY = "F"
    ALWAYS = "G"
    RELEASE = "R"


def piece_count(s: Any) -> int | None:
    """Number of convex pieces of a tube set (``None`` for the whole space).

    Parameters
    ----------
    s : object
        A tube set (a union with ``pieces``; also one convex set, or ``None`` for the whole
        space).

    Returns
    -------
    int or None
    """
    if s is None or is_whole_space(s):
        return None
    pieces = getattr(s, "pieces", None)
    if pieces is None:
        return 1
    return len(pieces)


def _fmt_count(n: int | None) -> str:
    return "all" if n is None else str(n)


@dataclass(frozen=True)
class Tube:
    """A tube node: a set X_s for every step s (Definition 2.3).

    Parameters
    ----------
    label
        The subformula this tube stands for, as text.
    sets
        X_{offset}, X_{offset+1}, … (one entry when ``constant``), stored as tube sets
        (:func:`tube_set`: ``None`` given becomes :func:`whole_space`). Steps outside the stored
        range are empty: :meth:`at` returns :func:`empty_set`.
    approximation
        How every set of the tube relates to the exact set it stands for (sound trees use
        EXACT or INNER).
    child
        The operator child (``None`` for a leaf).
    time_base
        ``"absolute"`` or ``"relative"`` (see module docstring).
    offset
        The step of ``sets[0]``.
    constant
        One set valid at every step.
    by_activation
        For relative tubes whose sets depend on the activation step: a tuple of
        ``(activation_step, sets)`` pairs; ``sets`` is then the tube for the first activation.
    meaning
        One sentence saying what the set at a step is (e.g. "states from which the remaining
        tasks are satisfiable").
    formula
        The subformula object (``hierstl.stl`` node), if any.
    dim
        The state dimension (inferred from the sets; needed only when every set is ``None``).
    """

    label: str
    sets: tuple[Any, ...]
    approximation: Approximation
    child: Operator | None = None
    time_base: str = "absolute"
    offset: int = 0
    constant: bool = False
    by_activation: tuple[tuple[int, tuple[Any, ...]], ...] = ()
    meaning: str = ""
    formula: Any = field(default=None, compare=False, repr=False)
    dim: int | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.time_base not in ("absolute", "relative"):
            raise ValueError(f"Tube {self.label!r}: time_base must be 'absolute' or 'relative'")
        if not isinstance(self.sets, tuple) or len(self.sets) == 0:
            raise ValueError(f"Tube {self.label!r}: sets must be a non-empty tuple")
        self._normalize_sets()
        if self.constant and len(self.sets) != 1:
            raise ValueError(f"Tube {self.label!r}: a constant tube holds exactly one set")
        if not isinstance(self.approximation, Approximation):
            raise TypeError(f"Tube {self.label!r}: approximation must be an Approximation flag")

    def _normalize_sets(self) -> None:
        """Store every set as a tube set (:func:`tube_set`) and fix ``dim``."""
        seqs = [self.sets, *(seq for _, seq in self.by_activation)]
        dims = {int(x.dim) for seq in seqs for x in seq if isinstance(x, Polytope | PolytopeUnion)}
        if self.dim is not None:
            dims.add(int(self.dim))
        if len(dims) != 1:
            raise ValueError(f"Tube {self.label!r}: "
                             + ("sets of different dimensions " + str(sorted(dims)) if dims
                                else "every set is None: pass dim"))
        dim = dims.pop()
        done: dict[int, tuple[Any, Any]] = {}  # by identity: shared sets stay shared

        def conv(x: Any) -> Any:
            hit = done.get(id(x))
            if hit is None:
                hit = done[id(x)] = (x, x if isinstance(x, PolytopeUnion) else tube_set(x, dim))
            return hit[1]

        def conv_seq(seq: tuple[Any, ...]) -> tuple[Any, ...]:
            if all(isinstance(x, PolytopeUnion) for x in seq):
                return seq
            hit = done.get(id(seq))
            if hit is None:
                hit = done[id(seq)] = (seq, tuple(map(conv, seq)))
            return hit[1]

        try:
            object.__setattr__(self, "sets", conv_seq(self.sets))
            object.__setattr__(self, "by_activation", tuple(
                (k, conv_seq(seq)) for k, seq in self.by_activation))
        except TypeError as exc:
            raise TypeError(f"Tube {self.label!r}: {exc}") from None
        object.__setattr__(self, "dim", dim)

    # -- access ---------------------------------------------------------------------------
    @property
    def is_leaf(self) -> bool:
        """True for leaves (no operator child)."""
        return self.child is None

    @property
    def steps(self) -> range:
        """The steps for which a set is stored (``range(offset, offset + len(sets))``)."""
        return range(self.offset, self.offset + len(self.sets))

    @property
    def activations(self) -> tuple[int, ...]:
        """Activation steps with their own sequence (empty if the tube does not depend on it)."""
        return tuple(k for k, _ in self.by_activation)

    def sequence(self, activation: int | None = None) -> tuple[Any, ...]:
        """The stored set sequence (for ``activation`` if the tube depends on it).

        Parameters
        ----------
        activation : int, optional
            Activation step (only for tubes with ``by_activation``).

        Returns
        -------
        tuple
            The sets from step ``offset`` on.

        Raises
        ------
        KeyError
            If the tube stores no sequence for ``activation``.
        """
        if activation is None or not self.by_activation:
            return self.sets
        for k, seq in self.by_activation:
            if k == activation:
                return seq
        raise KeyError(
            f"Tube {self.label!r} has no sequence for activation step {activation}; "
            f"stored activations: {self.activations[0]}…{self.activations[-1]}"
        )

    def at(self, step: int, activation: int | None = None) -> Any:
        """The set at ``step`` (absolute or relative, see :attr:`time_base`).

        Returns the empty set (:func:`empty_set`) for steps outside the stored range of a
        non-constant tube.

        Parameters
        ----------
        step : int
            The step (absolute or relative, per :attr:`time_base`).
        activation : int, optional
            Activation step (only for tubes with ``by_activation``).

        Returns
        -------
        PolytopeUnion
            The tube set (:func:`whole_space` for no constraint).

        Raises
        ------
        KeyError
            If the tube stores no sequence for ``activation``.
        """
        if self.constant:
            return self.sets[0]
        seq = self.sequence(activation)
        i = int(step) - self.offset
        if i < 0 or i >= len(seq):
            return empty_set(self.dim)
        return seq[i]

    def pieces(self, step: int, activation: int | None = None) -> int | None:
        """Number of convex pieces at ``step`` (0 outside the stored range, None: whole space).

        Parameters
        ----------
        step : int
            The step (absolute or relative, per :attr:`time_base`).
        activation : int, optional
            Activation step (only for tubes with ``by_activation``).

        Returns
        -------
        int or None
        """
        return piece_count(self.at(step, activation))

    def children(self) -> tuple[Tube, ...]:
        """The operator child's tubes (empty for a leaf)."""
        return () if self.child is None else self.child.children

    # -- text and plots ---------------------------------------------------------------------
    def summary(self) -> str:
        """One line: label, time base, stored steps and pieces at a few steps, flag."""
        flag = self.approximation.name
        if self.constant:
            count = _fmt_count(piece_count(self.sets[0]))
            return f"tube {self.label!r} [constant] pieces={count} {flag}"
        n = len(self.sets)
        picks = sorted({0, n // 4, n // 2, (3 * n) // 4, n - 1})
        counts = " ".join(
            f"{self.offset + i}:{_fmt_count(piece_count(self.sets[i]))}" for i in picks
        )
        base = "k" if self.time_base == "absolute" else "s"
        extra = ""
        if self.by_activation:
            acts = self.activations
            distinct = len({id(seq) for _, seq in self.by_activation})
            extra = f" activations {acts[0]}…{acts[-1]} ({distinct} distinct)"
        return (
            f"tube {self.label!r} [{base}={self.offset}…{self.offset + n - 1}] "
            f"pieces@{base} {counts}{extra} {flag}"
        )

    def plot(self, step: int, ax: Any = None, activation: int | None = None, **kw: Any) -> Any:
        """Plot the (2-D) set at ``step`` on ``ax`` (created if ``None``); returns the axes.

        Parameters
        ----------
        step : int
            The step (absolute or relative, per :attr:`time_base`).
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; new ``pyplot`` axes if ``None``.
        activation : int, optional
            Activation step (only for tubes with ``by_activation``).
        **kw
            Passed to each piece's ``plot`` (``alpha`` defaults to 0.4).

        Returns
        -------
        matplotlib.axes.Axes

        Raises
        ------
        ValueError
            If no set is stored at ``step`` or the set is the whole space.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        s = self.at(step, activation)
        if not s.pieces:
            raise ValueError(f"Tube {self.label!r} stores no set at step {step}")
        if is_whole_space(s):
            raise ValueError(f"Tube {self.label!r} is the whole space at step {step}")
        kw.setdefault("alpha", 0.4)
        pieces = getattr(s, "pieces", None) or (s,)
        for p in pieces:
            if hasattr(p, "plot"):
                p.plot(ax, **kw)
            else:  # pragma: no cover - set layer always provides plot
                v = p.vertices()
                ax.fill(v[:, 0], v[:, 1], **kw)
        ax.set_title(f"{self.label} at {'k' if self.time_base == 'absolute' else 's'}={step}")
        return ax


@dataclass(frozen=True)
class Operator:
    """An operator node (Definition 2.3).

    Parameters
    ----------
    kind
        ∧, ∨, U, F or G.
    children
        Tube children (two for U: left, right).
    interval
        Window in steps ``(a, b)``; ``b`` is ``None`` for an unbounded window; ``None`` for ∧/∨.
    time_interval
        The window as written in the formula (time units), for display.
    """

    kind: OperatorKind
    children: tuple[Tube, ...]
    interval: tuple[int, int | None] | None = None
    time_interval: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not self.children:
            raise ValueError(f"operator {self.kind.value} needs at least one tube child")
        if self.kind in (OperatorKind.UNTIL, OperatorKind.RELEASE) and len(self.children) != 2:
            raise ValueError(f"operator {self.kind.value} needs exactly two tube children "
                             "(left, right)")
        if self.kind in (OperatorKind.EVENTUALLY, OperatorKind.ALWAYS) and len(self.children) != 1:
            raise ValueError(f"operator {self.kind.value} needs exactly one tube child")
        if self.kind in (OperatorKind.UNTIL, OperatorKind.RELEASE, OperatorKind.EVENTUALLY,
                         OperatorKind.ALWAYS):
            if self.interval is None:
                raise ValueError(f"operator {self.kind.value} needs an interval")

    def summary(self) -> str:
        """The operator with its window in steps (and time units)."""
        if self.interval is None:
            return self.kind.value
        a, b = self.interval
        steps = f"[{a},{'∞' if b is None else b}] steps"
        if self.time_interval is not None:
            ta, tb = self.time_interval
            steps += f" = [{ta:g},{tb:g}] time"
        return f"{self.kind.value} {steps}"


@dataclass(frozen=True)
class TTLT:
    """A constructed tTLT together with what it guarantees.

    Parameters
    ----------
    root
        The root tube (absolute time; the satisfiable set is ``root.at(0)``).
    system
        ``"abstract"`` (deterministic Σ′, for φ^ε) or ``"concrete"`` (robust, Σ, for φ).
    guarantee
        Plain-text statement of what the tree guarantees (exact / under-approximation, fragment).
    sampling_period
        τ_{k+1} − τ_k used to convert windows to steps.
    horizon
        Last absolute step for which the root tube is stored.
    plan
        Compiled data the online synthesis reads (see :mod:`hierstl.ttlt.construct`).
    notes
        Approximation bounds and other remarks (e.g. inner polygons of norm balls).
    formula
        The formula the tree was built for.
    eps
        The precision ε of φ^ε when the tree was built by Algorithm 1
        (:func:`hierstl.hierarchy.initialize`), else ``None``.
    """

    root: Tube
    system: str
    guarantee: str
    sampling_period: float
    horizon: int
    plan: Any = field(default=None, compare=False, repr=False)
    notes: tuple[str, ...] = ()
    formula: Any = field(default=None, compare=False, repr=False)
    eps: float | None = None

    @property
    def approximation(self) -> Approximation:
        """Flag of the root tube (EXACT or INNER for sound trees)."""
        return self.root.approximation

    @property
    def guaranteed(self) -> bool:
        """Whether every root state can satisfy the formula (root flag EXACT or INNER); an
        OUTER/UNKNOWN tree guarantees nothing."""
        return self.root.approximation in (Approximation.EXACT, Approximation.INNER)

    def satisfiable_set(self) -> Any:
        """The root set at k = 0: initial states from which the formula is satisfiable."""
        return self.root.at(0)

    def tubes(self) -> Iterator[Tube]:
        """All tube nodes, depth first (root first)."""
        stack: list[Tube] = [self.root]
        while stack:
            t = stack.pop()
            yield t
            stack.extend(reversed(t.children()))

    def find(self, label: str) -> Tube:
        """The first tube whose label equals ``label`` (KeyError naming the labels otherwise).

        Parameters
        ----------
        label : str
            The tube label (subformula text) to look for.

        Returns
        -------
        Tube

        Raises
        ------
        KeyError
            If no tube has that label; the message lists the labels.
        """
        for t in self.tubes():
            if t.label == label:
                return t
        raise KeyError(f"no tube labelled {label!r}; labels: {[t.label for t in self.tubes()]}")

    def depth(self) -> int:
        """Number of tube levels."""

        def rec(t: Tube) -> int:
            return 1 + max((rec(c) for c in t.children()), default=0)

        return rec(self.root)

    def __str__(self) -> str:
        lines = [
            f"tTLT on the {self.system} system (τ = {self.sampling_period:g}, "
            f"root stored for k = 0…{self.horizon})",
            f"guarantee: {self.guarantee}",
        ]
        lines += [f"note: {n}" for n in self.notes]

        def rec(t: Tube, prefix: str, last: bool, top: bool) -> None:
            branch = "" if top else ("└─ " if last else "├─ ")
            lines.append(prefix + branch + t.summary())
            child_prefix = prefix + ("" if top else ("   " if last else "│  "))
            if t.child is not None:
                lines.append(child_prefix + "└─ " + t.child.summary())
                kids: Sequence[Tube] = t.child.children
                for i, c in enumerate(kids):
                    rec(c, child_prefix + "   ", i == len(kids) - 1, False)

        rec(self.root, "", True, True)
        return "\n".join(lines)
