"""Definition 3.1: admissibility of the control interface ``u_v``.

The first bullet — ``u_v(v, x, z) ∈ U`` over the ε-set and ``U′`` — is checked exactly for affine
triples (support functions; for a ball ``U`` a bracketed norm supremum), by counterexample search
otherwise. The second bullet quantifies over *arbitrary* past inputs ``u ∈ U``; for an unstable Σ
this makes every interface inadmissible (:func:`literal_admissibility_witness`). We certify the
first bullet over the whole ε-set; together with the one-step relation (ε-set invariant under
``u = u_v``) this gives ``u_k ∈ U`` along every closed-loop trajectory, by induction.
"""

from __future__ import annotations

import math

import numpy as np

from hierstl.interface import Interface
from hierstl.sets.queries import (
    is_ball,
    is_polytope,
    set_extreme_points,
    set_support_points,
)
from hierstl.systems import AbstractSystem, ConcreteSystem

from .affine_pair import affine_pair, unconstrained_note
from .readings import check_triple_and_eps, document_parameters
from .reports import TOL, CheckReport, Verdict, Witness, format_value, tolerance_of
from .supremum import Term, max_linear, max_norm
from .witness import (
    Layout,
    center_point,
    input_violation,
    make_sampler,
    make_witness,
    output_error,
    search_max,
    search_report,
    set_constraint,
    unbounded_report,
    unit_facets,
    zero_or_center,
)

__all__ = [
    "check_admissibility",
    "literal_admissibility_witness",
]


@document_parameters
def check_admissibility(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    eps: float,
    *,
    n_starts: int = 12,
    seed: int = 0,
) -> CheckReport:
    """Def. 3.1 (first bullet): ``u_v(v, x, z) ∈ U`` for all ``(x, z)`` with
    ``‖h(x) − κ(z)‖ ≤ ε`` and all ``v ∈ U′`` (= ``abstract.V``).

    Exact for affine pairs: for a polytope ``U`` the supremum of every facet functional is a sum
    of support functions (reported per facet: for a box, the worst-case input per component); for
    a ball ``U`` the worst-case ``‖u − c_U‖`` is bracketed (see :func:`max_norm`). Otherwise a
    counterexample search. See the module docstring for the second bullet.

    Parameters
    ----------
    {triple}
    {eps}
    {search}

    Returns
    -------
    CheckReport

    {raises}
    """
    eps = check_triple_and_eps(concrete, abstract, interface, eps)
    U, Vs = concrete.U, abstract.V
    name = "admissibility (Def. 3.1)"
    notes = [
        "second bullet read along closed-loop trajectories (u = u_v): follows from this check "
        "plus the one-step relation (ε-set invariant), by induction"
    ]
    pair = affine_pair(concrete, abstract, interface)

    def viol(x, z, v, w, u):
        return input_violation(U, u)

    if pair is None:
        return _admissibility_search(concrete, abstract, interface, eps, name, notes, n_starts,
                                     seed)
    un = unconstrained_note(pair)
    if un:
        notes.append(un)
    R, L = pair.itf.stacked()
    terms = [Term("xi", L, "cyl", M=pair.out_err(), eps=eps), Term("v", R, "set", S=Vs)]
    details: list[tuple[str, float]] = []
    for i in range(concrete.n_u):
        e_i = np.eye(concrete.n_u)[i]
        sup_i = max(max_linear(terms, e_i)[0], max_linear(terms, -e_i)[0])
        details.append((f"worst-case |u_{i + 1}|", sup_i))
    if is_polytope(U):
        return _admissibility_polytope(concrete, abstract, interface, pair, terms, details, eps,
                                       name, notes, viol)
    return _admissibility_ball(concrete, abstract, interface, pair, terms, details, eps, name,
                               notes, viol)


def _admissibility_polytope(concrete, abstract, interface, pair, terms, details, eps, name, notes,
                            viol) -> CheckReport:
    """Def. 3.1 for a polytope ``U``: the supremum of every facet functional, exactly."""
    U, Vs = concrete.U, abstract.V
    A, b = unit_facets(U)
    worst, worst_i = -math.inf, 0
    worst_pts: dict[str, np.ndarray] = {}
    for i, (a, b_i) in enumerate(zip(A, b, strict=True)):
        val, pts = max_linear(terms, a)
        details.append((f"sup a_{i}·u (a_{i} = {format_value(a)}, b = {b_i:.6g})", val))
        if val - b_i > worst:
            worst, worst_pts, worst_i = val - b_i, pts, i
    ns = max_norm(terms)
    if math.isfinite(ns.upper):
        details.append(("worst-case ‖u‖ (attained)", ns.lower))
    if not math.isfinite(worst):
        return _unbounded_admissibility(concrete, abstract, interface, pair, worst_pts, eps,
                                        name, notes, viol)
    thr = 0.0
    val = worst
    if val <= thr + tolerance_of(float(np.max(np.abs(b)))):
        return CheckReport(
            name, Verdict.CERTIFIED, val, thr, thr - val, "exact",
            "max over facets of (sup a_i·u − b_i) by support functions of the ε-set and U′",
            details=tuple(details), notes=tuple(notes),
        )
    x, z = pair.split(worst_pts["xi"])
    wit = make_witness(concrete, abstract, interface, x, z, worst_pts["v"], None,
                   f"facet {worst_i} violation a·u − b", viol, 0.0, eps, Vs, None)
    return CheckReport(
        name, Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE, val, thr,
        thr - val, "exact", "support-function maximizer of the worst facet", wit,
        details=tuple(details), notes=tuple(notes),
    )


def _admissibility_ball(concrete, abstract, interface, pair, terms, details, eps, name, notes,
                        viol) -> CheckReport:
    """Def. 3.1 for a ball ``U``: the worst-case ``‖u − c_U‖``, bracketed."""
    U, Vs = concrete.U, abstract.V
    c = np.asarray(U.center, dtype=float)
    r = float(U.radius)
    ns = max_norm([*terms, Term("c", np.eye(concrete.n_u), "point", c=-c)])
    if ns.unbounded is not None:
        return _unbounded_admissibility(concrete, abstract, interface, pair,
                                        {ns.unbounded[0]: ns.unbounded[1]}, eps, name, notes, viol)
    details.append(("worst-case ‖u − c_U‖ (attained)", ns.lower))
    details.append(("worst-case ‖u − c_U‖ (upper bound)", ns.upper))
    kind = "exact" if ns.exact else "bracketed (sound upper bound)"
    if ns.upper <= r + tolerance_of(r):
        return CheckReport(name, Verdict.CERTIFIED, ns.upper, r, r - ns.upper, kind, ns.method,
                           lower=ns.lower, upper=ns.upper, details=tuple(details),
                           notes=tuple(notes))
    x, z = pair.split(ns.points["xi"])

    def dist(x, z, v, w, u):
        return np.linalg.norm(u - c)

    wit = make_witness(concrete, abstract, interface, x, z, ns.points["v"], None, "‖u − c_U‖", dist,
                   r, eps, Vs, None)
    verdict = Verdict.FALSIFIED if wit.confirmed else Verdict.INCONCLUSIVE
    return CheckReport(name, verdict, ns.lower if wit.confirmed else ns.upper, r,
                       r - (ns.lower if wit.confirmed else ns.upper), kind, ns.method, wit,
                       ns.lower, ns.upper, tuple(details), tuple(notes))


def _unbounded_admissibility(concrete, abstract, interface, pair, pts, eps, name, notes, viol):
    v0 = center_point(abstract.V)

    def witness_at(x, z):
        return make_witness(concrete, abstract, interface, x, z, v0, None, "a·u − b (U violation)",
                        viol, 0.0, eps, abstract.V, None,
                        "the ε-set is unbounded in a direction that moves u")

    return unbounded_report(name, pair, pts["xi"], witness_at, 0.0,
                             "u_v is unbounded over the ε-set", notes)


def _admissibility_search(concrete, abstract, interface, eps, name, notes, n_starts, seed):
    lay = Layout(concrete.n_x, abstract.n_z, abstract.n_v, 0)
    U, Vs = concrete.U, abstract.V

    def obj(th):
        x, z, v, _ = lay.split(th)
        return input_violation(U, interface(v, x, z))

    def cons(th):
        x, z, v, _ = lay.split(th)
        e = eps**2 - np.sum((concrete.output(x) - abstract.output(z)) ** 2, axis=-1)
        return np.concatenate([e[..., None], set_constraint(Vs, v)], axis=-1)

    best, th = search_max(obj, cons, make_sampler(lay, eps, Vs, None), n_starts=n_starts, seed=seed)
    return search_report(concrete, abstract, interface, name, best, th, lay, 0.0,
                          "U violation (distance outside U)",
                          lambda x, z, v, w, u: input_violation(U, u), eps, Vs, None, notes)


@document_parameters
def literal_admissibility_witness(
    concrete: ConcreteSystem, abstract: AbstractSystem, interface: Interface, eps: float,
) -> Witness:
    """A one-step counterexample to the *literal* second bullet of Def. 3.1.

    Start at ``x₀ = z₀ = 0`` (in ``X₀``), apply an arbitrary ``u₀ ∈ U`` (the extreme point of
    ``U`` farthest from 0), ``v₀`` = the centre of ``U′`` and ``w₀ = 0`` (or the centre of ``W``);
    then check ``u_v(v₁, x₁, z₁) ∈ U`` for the centre ``v₁`` of ``U′``. Returns the witness
    (``confirmed`` says whether it violates).

    Parameters
    ----------
    {triple}
    {eps}

    Returns
    -------
    Witness

    {raises}
    """
    eps = check_triple_and_eps(concrete, abstract, interface, eps)
    U = concrete.U
    n_u = concrete.n_u
    if is_ball(U):
        d = np.zeros(n_u)
        d[0] = 1.0
        u0 = set_support_points(U, d[None, :])[0]
    else:
        Vt = set_extreme_points(U)
        u0 = Vt[int(np.argmax(np.linalg.norm(Vt, axis=1)))]
    v0 = center_point(abstract.V)
    w0 = zero_or_center(concrete.W)
    x0 = np.zeros(concrete.n_x)
    z0 = np.zeros(abstract.n_z)
    x1 = concrete.step(x0, u0, w0)
    z1 = abstract.step(z0, v0)
    u1 = interface(v0, x1, z1)
    val = float(input_violation(U, u1))
    return Witness(x1, z1, v0, None, u1, "distance of u₁ outside U", val, 0.0,
                   val > TOL and float(output_error(concrete, abstract, x0, z0)) <= eps,
                   f"after x₀ = z₀ = 0, u₀ = {format_value(u0)} ∈ U, v₀ = {format_value(v0)}, "
                   f"w₀ = {format_value(w0)}")
