"""Reports of the relation checks: :class:`Verdict`, :class:`Witness`, :class:`CheckReport`,
:class:`CompositeReport` (Definitions 3.1–3.3 and Theorem 3.1 of Yu & Dimarogonas).

* ``CERTIFIED`` — the property holds; the evidence is a bound computed *exactly* (support
  functions, extreme points, spectral norms) or a *sound upper bound* (said which);
* ``FALSIFIED`` — a concrete witness ``(x, z, v, w)`` violates the property, and it does so when
  re-evaluated through the real callables ``f, h, g, κ, u_v`` (``Witness.confirmed``);
* ``INCONCLUSIVE`` — no proof and no counterexample (the best value found is reported).
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from hierstl._html import html_notes, html_table, html_title

__all__ = [
    "TOL",
    "CheckReport",
    "CompositeReport",
    "Verdict",
    "Witness",
    "conjoin_verdicts",
    "labelled_number",
]


TOL = 1e-9


def tolerance_of(threshold: float) -> float:
    """The slack of a verdict: ``value ≤ threshold + TOL·max(1, |threshold|)`` certifies.

    Parameters
    ----------
    threshold : float
        The bound.

    Returns
    -------
    float
    """
    return TOL * max(1.0, abs(threshold))


class Verdict(Enum):
    """Outcome of a check.

    Attributes
    ----------
    CERTIFIED
        The property holds (exact bound or sound upper bound).
    FALSIFIED
        A witness, confirmed through the real maps, violates it.
    INCONCLUSIVE
        Neither a proof nor a confirmed counterexample.
    """

    CERTIFIED = "CERTIFIED"
    FALSIFIED = "FALSIFIED"
    INCONCLUSIVE = "INCONCLUSIVE"

    def __str__(self) -> str:
        return self.value


def conjoin_verdicts(verdicts: list[Verdict]) -> Verdict:
    """All certified → CERTIFIED; any falsified → FALSIFIED; else INCONCLUSIVE.

    Parameters
    ----------
    verdicts : list of Verdict
        The verdicts of the parts of a conjunction.

    Returns
    -------
    Verdict
    """
    if any(v is Verdict.FALSIFIED for v in verdicts):
        return Verdict.FALSIFIED
    if all(v is Verdict.CERTIFIED for v in verdicts):
        return Verdict.CERTIFIED
    return Verdict.INCONCLUSIVE


def format_value(a: Any) -> str:
    """A number or an array in 6 significant digits (``[a, b]`` for arrays).

    Parameters
    ----------
    a : float or array_like
        The value.

    Returns
    -------
    str
    """
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return f"{float(a):.6g}"
    return "[" + ", ".join(f"{float(t):.6g}" for t in a.reshape(-1)) + "]"


def labelled_number(pairs: tuple[tuple[str, float], ...], label: str, missing: str) -> float:
    """The number labelled ``label`` among ``(label, number)`` pairs (a report's details, a
    paper report's numbers); ``KeyError(missing)`` if no pair has this label.

    Parameters
    ----------
    pairs : tuple of (str, float)
        The labelled numbers.
    label : str
        The label looked for.
    missing : str
        The message of the ``KeyError``.
    """
    for k, v in pairs:
        if k == label:
            return v
    raise KeyError(missing)


@dataclass(frozen=True, eq=False)
class Witness:
    """A concrete counterexample, re-evaluated through the real maps.

    Parameters
    ----------
    x, z, v, w : arrays
        The point (``w`` may be ``None`` where no disturbance enters).
    u : array or None
        ``u_v(v, x, z)``.
    quantity : str
        What was evaluated (e.g. ``"‖h(x⁺) − κ(z⁺)‖"``).
    value, threshold : float
        Its value at the witness and the bound it should respect.
    confirmed : bool
        Re-evaluation through ``f, h, g, κ, u_v`` shows ``value > threshold`` and the point
        satisfies the preconditions (ε-set, ``v ∈ U′``, disturbance bound).
    note : str
    """

    x: np.ndarray
    z: np.ndarray
    v: np.ndarray | None
    w: np.ndarray | None
    u: np.ndarray | None
    quantity: str
    value: float
    threshold: float
    confirmed: bool
    note: str = ""

    def __str__(self) -> str:
        parts = [f"x = {format_value(self.x)}", f"z = {format_value(self.z)}"]
        if self.v is not None:
            parts.append(f"v = {format_value(self.v)}")
        if self.w is not None:
            parts.append(f"w = {format_value(self.w)}")
        if self.u is not None:
            parts.append(f"u = {format_value(self.u)}")
        s = (
            f"witness {', '.join(parts)}: {self.quantity} = {self.value:.6g} > {self.threshold:.6g}"
            f" ({'confirmed by re-evaluation' if self.confirmed else 'NOT confirmed'})"
        )
        return s + (f"; {self.note}" if self.note else "")


@dataclass(frozen=True, eq=False)
class CheckReport:
    """Result of one check.

    Parameters
    ----------
    name : str
        Which property (with the paper's definition number).
    verdict : Verdict
    value : float
        The checked worst case: the certifying bound when CERTIFIED, the witness value when
        FALSIFIED, the best value found when INCONCLUSIVE.
    threshold : float
        The bound the worst case must respect (``value ≤ threshold`` means the property holds).
    margin : float
        ``threshold − value``.
    bound_kind : str
        ``"exact"``, ``"sound upper bound"``, ``"attained by witness"``, ``"search"``…
    evidence : str
        How the verdict was reached.
    witness : Witness or None
    lower, upper : float or None
        Attained value and sound upper bound of the supremum, where computed.
    details : tuple of (label, value)
        Extra numbers (e.g. worst-case input per component).
    notes : tuple of str
        Readings used, unconstrained directions, caveats.
    """

    name: str
    verdict: Verdict
    value: float
    threshold: float
    margin: float
    bound_kind: str
    evidence: str
    witness: Witness | None = None
    lower: float | None = None
    upper: float | None = None
    details: tuple[tuple[str, float], ...] = ()
    notes: tuple[str, ...] = ()

    def detail(self, label: str) -> float:
        """The extra number with this label.

        Parameters
        ----------
        label : str
            One of the labels of :attr:`details`.

        Returns
        -------
        float

        Raises
        ------
        KeyError
            If the report has no such detail.
        """
        return labelled_number(self.details, label, f"no detail {label!r} in report {self.name!r}")

    def __str__(self) -> str:
        lines = [
            f"{self.name}: {self.verdict}  (worst case {self.value:.6g} vs bound "
            f"{self.threshold:.6g}, margin {self.margin:+.6g}; {self.bound_kind})",
            f"  evidence: {self.evidence}",
        ]
        if self.lower is not None and self.upper is not None:
            lines.append(f"  supremum in [{self.lower:.9g}, {self.upper:.9g}]")
        for k, v in self.details:
            lines.append(f"  {k} = {v:.6g}")
        if self.witness is not None:
            lines.append(f"  {self.witness}")
        for n in self.notes:
            lines.append(f"  note: {n}")
        return "\n".join(lines)

    def _rows(self) -> list[tuple[str, Any]]:
        rows: list[tuple[str, Any]] = [
            ("verdict", self.verdict), ("worst case", self.value), ("bound", self.threshold),
            ("margin", self.margin), ("bound kind", self.bound_kind), ("evidence", self.evidence),
        ]
        if self.lower is not None and self.upper is not None:
            rows.append(("supremum in", f"[{self.lower:.9g}, {self.upper:.9g}]"))
        rows.extend(self.details)
        if self.witness is not None:
            rows.append(("witness", str(self.witness)))
        return rows

    def _repr_html_(self) -> str:
        return (html_title(self.name) + html_table(("quantity", "value"), self._rows())
                + html_notes(self.notes))


@dataclass(frozen=True, eq=False)
class CompositeReport:
    """A conjunction of checks (e.g. the three conditions of Theorem 3.1).

    Parameters
    ----------
    name : str
        Which property (with the paper's number).
    verdict : Verdict
        :func:`conjoin_verdicts` of the parts' verdicts.
    parts : tuple of CheckReport or CompositeReport
        The checks of the conjunction.
    notes : tuple of str
        Readings used, caveats.
    """

    name: str
    verdict: Verdict
    parts: tuple[CheckReport | CompositeReport, ...]
    notes: tuple[str, ...] = ()

    def part(self, prefix: str) -> CheckReport | CompositeReport:
        """The first part whose name starts with ``prefix``.

        Parameters
        ----------
        prefix : str
            The start of the part's name (e.g. ``"(6)"``, ``"admissibility"``).

        Returns
        -------
        CheckReport or CompositeReport

        Raises
        ------
        KeyError
            If no part's name starts with ``prefix``.
        """
        for p in self.parts:
            if p.name.startswith(prefix):
                return p
        raise KeyError(f"no part starting with {prefix!r} in {self.name!r}")

    def check(self, prefix: str) -> CheckReport:
        """The first part whose name starts with ``prefix``, which must be a single check.

        Parameters
        ----------
        prefix : str
            The start of the part's name (e.g. ``"Def. 3.3 (ii)"``).

        Returns
        -------
        CheckReport
            The check, with its worst-case ``value``, ``threshold`` and ``witness``.

        Raises
        ------
        KeyError
            If no part's name starts with ``prefix``.
        TypeError
            If that part is a conjunction (a :class:`CompositeReport`: read it with
            :meth:`part`).
        """
        p = self.part(prefix)
        if not isinstance(p, CheckReport):
            raise TypeError(f"part {p.name!r} of {self.name!r} is a conjunction of "
                            f"{len(p.parts)} checks, not a single check (read it with part())")
        return p

    def __str__(self) -> str:
        lines = [f"{self.name}: {self.verdict}"]
        for p in self.parts:
            lines.extend("  " + ln for ln in str(p).splitlines())
        for n in self.notes:
            lines.append(f"  note: {n}")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        summary: list[tuple[Any, ...]] = []
        for p in self.parts:
            if isinstance(p, CheckReport):
                summary.append((p.name, p.verdict, p.value, p.threshold, p.margin, p.bound_kind))
            else:
                summary.append((p.name, p.verdict, "", "", "", "conjunction"))
        table = html_table(("part", "verdict", "worst case", "bound", "margin", "bound kind"),
                           summary)
        parts = "".join(f"<details><summary>{html.escape(p.name)}</summary>{p._repr_html_()}"
                        "</details>" for p in self.parts)
        return (html_title(f"{self.name}: {self.verdict}") + table + parts
                + html_notes(self.notes))


def composite(name: str, parts: list, notes: tuple[str, ...] = ()) -> CompositeReport:
    """The conjunction of ``parts`` with the combined verdict.

    Parameters
    ----------
    name : str
        Which property.
    parts : list of CheckReport or CompositeReport
        The checks.
    notes : tuple of str
        Readings used, caveats.

    Returns
    -------
    CompositeReport
    """
    return CompositeReport(name, conjoin_verdicts([p.verdict for p in parts]), tuple(parts), notes)
