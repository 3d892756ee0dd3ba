"""Set-layer benchmarks: controlled predecessors of unions and Section V backward tubes.

Rows (``run() -> list[dict]``, see ``benchmarks/run.py``):

1. ``pre_union_20``: one-step predecessor of a union of 20 random polygons for the Section V
   abstract system (A = [[1, 0.01], [0, 1]], B = 0.5 I, U′ = [−2.2, 2.2]²). Ours: closed-form 2-D
   Minkowski sum + preimage (:class:`hierstl.sets.Predecessor`). Peer: the ``polytope`` package,
   building the lifted polytope in (x, u) and calling ``polytope.projection`` onto x, per piece.
   Both results are compared (largest relative area difference over the pieces).
2. ``tube_30_box`` / ``tube_150_box``: backward steps ``Z_j = Pre(Z_{j−1})`` from a box target,
   no constraint (one polygon per step, gaining two edges per step); the peer runs the same
   recursion with ``polytope.projection`` for 30 steps (once; its cost grows with the polygon).
3. ``tube_150_safe_within``: 150 steps of ``Z_j = Z₀ ∪ (C ∩ Pre(Z_{j−1}))`` with C = workspace
   minus an obstacle (a union), fixpoint detection off (every step computed), with piece counts;
   and the same with fixpoint detection on.
"""

from __future__ import annotations

import warnings

import numpy as np

from hierstl.report import median_seconds
from hierstl.sets import Polytope, PolytopeUnion, Predecessor, backward_reachable_tube
from hierstl.sets.affine import AffineDynamics

A = np.array([[1.0, 0.01], [0.0, 1.0]])
B = 0.5 * np.eye(2)
U = Polytope.box([-2.2, -2.2], [2.2, 2.2])


def _median_time(fn, repeats: int) -> tuple[float, object]:
    """(seconds per call by the library's one timer, :func:`hierstl.report.median_seconds`; the
    value of the last call)."""
    last: list = [None]
    seconds = median_seconds(lambda: last.__setitem__(0, fn()), repeat=repeats)
    return seconds, last[0]


def _random_union(n: int, seed: int = 0) -> PolytopeUnion:
    rng = np.random.default_rng(seed)
    pieces = []
    for _ in range(n):
        c = rng.uniform(0, 20, 2)
        pts = c + rng.uniform(-1.5, 1.5, (8, 2))
        pieces.append(Polytope.from_vertices(pts))
    return PolytopeUnion(tuple(pieces))


def _peer_pre(pc, S: Polytope):
    """Lifted polytope {(x, u) : H (A x + B u) ≤ k, u ∈ U} projected onto x with `polytope`."""
    top = np.hstack((S.A @ A, S.A @ B))
    bot = np.hstack((np.zeros((U.n_constraints, 2)), U.A))
    lifted = pc.Polytope(np.vstack((top, bot)), np.concatenate((S.b, U.b)))
    return pc.projection(lifted, [1, 2])


def _import_peer():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import polytope as pc  # optional peer, imported on demand

    return pc


def run() -> list[dict]:
    pc = _import_peer()
    rows: list[dict] = []

    # 1. one-step Pre of a union of 20 polygons
    union = _random_union(20)
    pre = Predecessor(AffineDynamics(A, B), U)
    ours_s, ours = _median_time(lambda: pre(union), 21)
    peer_s, peer = _median_time(lambda: [_peer_pre(pc, p) for p in union.pieces], 3)
    diff = max(
        abs(Polytope(q.A, q.b).volume() - p.volume()) / p.volume()
        for p, q in zip(ours.pieces, peer, strict=True)
    )
    rows.append(
        {
            "name": "pre_union_20",
            "ours_s": ours_s,
            "peer": "polytope.projection (lifted, per piece)",
            "peer_s": peer_s,
            "ratio": peer_s / ours_s,
            "pieces": len(union),
            "max_rel_area_diff": diff,
        }
    )

    # 2. backward steps from a box target (one polygon per step; it gains two edges per step
    #    under the shear, so the peer's cost grows with the step index: it runs 30 steps only)
    target = Polytope.box([8, 8], [9, 9])
    peer_steps = 30
    ours_s, tube = _median_time(lambda: backward_reachable_tube(target, peer_steps, pre), 5)

    def peer_tube():
        Z = pc.Polytope(target.A, target.b)
        out = [Z]
        for _ in range(peer_steps):
            Z = _peer_pre(pc, Polytope(Z.A, Z.b))
            out.append(Z)
        return out

    peer_s, ptube = _median_time(peer_tube, 1)
    last_ours, last_peer = tube[-1], Polytope(ptube[-1].A, ptube[-1].b)
    rows.append(
        {
            "name": f"tube_{peer_steps}_box",
            "ours_s": ours_s,
            "peer": "polytope.projection (lifted, per step)",
            "peer_s": peer_s,
            "ratio": peer_s / ours_s,
            "steps": peer_steps,
            "final_vertices": len(last_ours.vertices()),
            "final_rel_area_diff": abs(last_ours.volume() - last_peer.volume())
            / last_ours.volume(),
        }
    )
    ours_s, tube = _median_time(lambda: backward_reachable_tube(target, 150, pre), 5)
    rows.append(
        {
            "name": "tube_150_box",
            "ours_s": ours_s,
            "steps": 150,
            "final_vertices": len(tube[-1].vertices()),
            "per_step_ms": 1e3 * ours_s / 150,
        }
    )

    # 3. 150 steps of the eventually-recursion inside workspace minus obstacle (a union)
    X = Polytope.box([0, 0], [10, 10])
    C = X.difference(Polytope.box([4, 3], [6, 7]))
    for detect in (False, True):
        ours_s, tube = _median_time(
            lambda d=detect: backward_reachable_tube(
                target, 150, pre, constraint=C, within=True, detect_fixpoint=d
            ),
            3,
        )
        counts = [len(z) if isinstance(z, PolytopeUnion) else 1 for z in tube]
        rows.append(
            {
                "name": "tube_150_safe_within" + ("_fixpoint" if detect else ""),
                "ours_s": ours_s,
                "steps": 150,
                "constraint_pieces": len(C),
                "max_pieces": max(counts),
                "final_pieces": counts[-1],
                "per_step_ms": 1e3 * ours_s / 150,
            }
        )
    return rows


if __name__ == "__main__":
    for row in run():
        print(row)
