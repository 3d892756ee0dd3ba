"""Definition 3.3: the robust approximate simulation relation Σ′ ⪯ Σ, checked directly.

Item (i): every ``x₀`` has a ``z₀`` with ``‖h(x₀) − κ(z₀)‖ ≤ ε``; item (ii), with the interface
supplying ``u``: ``u_v ∈ U`` over the ε-set (Def. 3.1) and
``sup ‖h(f(x, u_v, w)) − κ(g(z, v))‖ ≤ ε`` over the ε-set, ``U′`` and the disturbances. ``p(x)``
is treated as a disturbance ranging over its bound (sound; exact when ``p`` attains its bound
independently of the error, as ``0.1·sin`` does).
"""

from __future__ import annotations

import math

import numpy as np

from hierstl.interface import Interface
from hierstl.systems import AbstractSystem, ConcreteSystem

from .admissibility import check_admissibility
from .affine_pair import affine_pair, unconstrained_note
from .readings import (
    check_triple_and_eps,
    disturbance_set,
    document_parameters,
    reading_note,
    resolve_w_bar,
)
from .reports import CheckReport, CompositeReport, Verdict, Witness, composite, tolerance_of
from .supremum import Term, max_norm
from .witness import (
    Layout,
    center_point,
    make_sampler,
    make_witness,
    search_max,
    search_report,
    set_constraint,
    unbounded_report,
    zero_or_center,
)

__all__ = ["check_relation"]


@document_parameters
def check_relation(
    concrete: ConcreteSystem,
    abstract: AbstractSystem,
    interface: Interface,
    eps: float,
    *,
    disturbance: str = "ball",
    w_bar: float | None = None,
    n_starts: int = 12,
    seed: int = 0,
) -> CompositeReport:
    """Def. 3.3 directly, with the interface supplying the ``u`` of item (ii).

    Parts: (i) every ``x₀`` has a ``z₀`` with ``‖h(x₀) − κ(z₀)‖ ≤ ε``; (ii-a) ``u_v ∈ U`` over the
    ε-set (:func:`check_admissibility`); (ii-b) ``sup ‖h(f(x, u_v, w)) − κ(g(z, v))‖ ≤ ε`` over the
    ε-set, ``U′`` and the disturbances (``‖w‖ ≤ w̄`` or ``w ∈ W``). A FALSIFIED (ii-b) refutes
    this interface as the witness of Def. 3.3 (ii); another ``u ∈ U`` might still exist.

    Parameters
    ----------
    {triple}
    {eps}
    {disturbances}
    {search}

    Returns
    -------
    CompositeReport
        Parts (i), (ii-a) and (ii-b).

    {raises}
    """
    eps = check_triple_and_eps(concrete, abstract, interface, eps)
    wb = resolve_w_bar(concrete, w_bar)
    Ws = disturbance_set(concrete, disturbance, wb)
    notes = (reading_note(disturbance, wb),)
    parts = [
        _relation_item_i(concrete, abstract, eps),
        check_admissibility(concrete, abstract, interface, eps, n_starts=n_starts, seed=seed),
        _relation_item_ii(concrete, abstract, interface, eps, Ws, notes, n_starts, seed),
    ]
    return composite(f"relation Σ′ ⪯ Σ with ε = {eps:g} (Def. 3.3, u = u_v)", parts, notes)


def _relation_item_i(concrete, abstract, eps) -> CheckReport:
    name = "Def. 3.3 (i): ∀x₀ ∃z₀ with ‖h(x₀) − κ(z₀)‖ ≤ ε"
    if concrete.affine is not None and abstract.affine is not None:
        C, H = concrete.affine.C, abstract.affine.C
        res = C - H @ (np.linalg.pinv(H) @ C)
        gap = float(np.linalg.norm(res, 2))
        if gap <= 1e-10 * max(1.0, float(np.linalg.norm(C))):
            return CheckReport(name, Verdict.CERTIFIED, 0.0, eps, eps, "exact",
                               "range(C) ⊆ range(H): z₀ = H⁺ C x₀ gives zero output error")
        _, _, vt = np.linalg.svd(res)
        x0 = vt[0] * (2 * eps / gap)
        z0 = np.linalg.pinv(H) @ C @ x0
        err = float(np.linalg.norm(res @ x0))
        wit = Witness(x0, z0, None, None, None, "min_z ‖h(x₀) − κ(z)‖", err, eps, err > eps,
                      "z₀ = H⁺ C x₀ is the least-squares minimizer")
        return CheckReport(name, Verdict.FALSIFIED, err, eps, eps - err, "exact",
                           "range(C) ⊄ range(H)", wit)
    if abstract.affine is not None:
        H = abstract.affine.C
        if np.linalg.matrix_rank(H) == H.shape[0]:
            return CheckReport(name, Verdict.CERTIFIED, 0.0, eps, eps, "exact",
                               "κ(z) = H z with H of full row rank: z₀ = H⁺ h(x₀) gives "
                               "κ(z₀) = h(x₀) for any output map h")
    return CheckReport(name, Verdict.INCONCLUSIVE, math.nan, eps, math.nan, "not checked",
                       "non-affine output maps: item (i) needs a global search over z₀",
                       notes=("the paper assumes it without loss of generality",))


def _next_error_terms(concrete, pair, eps, Vs, Ws) -> list[Term]:
    """The next output error ``h(x⁺) − κ(z⁺)`` over the ε-set, ``U′``, the disturbances and the
    bound of ``p(x)``, as a sum of linear images of sets (for :func:`max_norm`)."""
    L, N, CE, c0 = pair.next_output_error()
    terms = [
        Term("xi", L, "cyl", M=pair.out_err(), eps=eps),
        Term("v", N, "set", S=Vs),
        Term("w", CE, "set", S=Ws),
        Term("c", np.eye(L.shape[0]), "point", c=c0),
    ]
    if pair.p_bound() is not None:
        terms.append(Term("p", concrete.affine.C, "set", S=pair.p_bound()))
    return terms


def _relation_item_ii(concrete, abstract, interface, eps, Ws, notes, n_starts, seed):
    name = "Def. 3.3 (ii): sup ‖h(x⁺) − κ(z⁺)‖ ≤ ε"
    Vs = abstract.V
    quantity = "‖h(x⁺) − κ(z⁺)‖"

    def nxt(x, z, v, w, u):
        return np.linalg.norm(
            concrete.output(concrete.step(x, u, w)) - abstract.output(abstract.step(z, v)),
            axis=-1,
        )

    lay = Layout(concrete.n_x, abstract.n_z, abstract.n_v, concrete.n_w)

    def obj(th):
        x, z, v, w = lay.split(th)
        return nxt(x, z, v, w, interface(v, x, z))

    def cons(th):
        x, z, v, w = lay.split(th)
        e = eps**2 - np.sum((concrete.output(x) - abstract.output(z)) ** 2, axis=-1)
        return np.concatenate([e[..., None], set_constraint(Vs, v), set_constraint(Ws, w)],
                              axis=-1)

    pair = affine_pair(concrete, abstract, interface)
    if pair is None:
        best, th = search_max(obj, cons, make_sampler(lay, eps, Vs, Ws), n_starts=n_starts,
                              seed=seed)
        return search_report(concrete, abstract, interface, name, best, th, lay, eps, quantity,
                              nxt, eps, Vs, Ws, notes)
    terms = _next_error_terms(concrete, pair, eps, Vs, Ws)
    nonlin = pair.p_bound() is not None
    extra_notes = list(notes)
    un = unconstrained_note(pair)
    if un:
        extra_notes.append(un)
    ns = max_norm(terms, seed)
    if ns.unbounded is not None:
        v0, w0 = center_point(Vs), zero_or_center(Ws)

        def witness_at(x, z):
            return make_witness(concrete, abstract, interface, x, z, v0, w0, quantity, nxt, eps,
                                eps,
                            Vs, Ws, "the ε-set is unbounded in a direction that moves the error")

        return unbounded_report(name, pair, ns.unbounded[1], witness_at, eps,
                                 "next output error unbounded over the ε-set", extra_notes)
    if nonlin:
        extra_notes.append("p(x) bounded by its set and treated as an independent disturbance "
                           "(sound upper bound; exact if p attains its bound for every error)")
    kind = "exact" if ns.exact else "bracketed (sound upper bound)"
    if nonlin:
        kind = "sound upper bound"
    if ns.upper <= eps + tolerance_of(eps):
        lower = ns.lower
        if nonlin:  # what the real p attains: search started near the bound's maximizer
            lower, _ = search_max(obj, cons, make_sampler(lay, eps, Vs, Ws), n_samples=2000,
                               n_starts=max(4, n_starts // 2), seed=seed)
            extra_notes.append(f"largest error attained with the real p(x) (search): {lower:.6g}")
        return CheckReport(name, Verdict.CERTIFIED, ns.upper, eps, eps - ns.upper, kind,
                           ns.method, lower=lower, upper=ns.upper, notes=tuple(extra_notes))
    x, z = pair.split(ns.points["xi"])
    wit = make_witness(concrete, abstract, interface, x, z, ns.points["v"], ns.points["w"],
                       quantity,
                   nxt, eps, eps, Vs, Ws)
    if not wit.confirmed:  # nonlinearity: the bound's maximizer is not realizable; search
        best, th = search_max(obj, cons, make_sampler(lay, eps, Vs, Ws), n_starts=n_starts,
                              seed=seed)
        rep = search_report(concrete, abstract, interface, name, best, th, lay, eps, quantity,
                             nxt, eps, Vs, Ws, extra_notes)
        return CheckReport(rep.name, rep.verdict, rep.value, eps, rep.margin, rep.bound_kind,
                           rep.evidence + f"; the sound upper bound {ns.upper:.6g} exceeds ε",
                           rep.witness, rep.value, ns.upper, notes=rep.notes)
    return CheckReport(name, Verdict.FALSIFIED, wit.value, eps, eps - wit.value, kind, ns.method,
                       wit, ns.lower, ns.upper, notes=tuple(extra_notes))
