"""Robustness speed of :mod:`hierstl.stl` against rtamt (measured in the same run).

Rows
----
* ``section_v_batch``: the Section V formula
  G[0,∞)(X ∧ ¬O) ∧ F[0,35] G[0,5] S1 ∧ F[50,75] S2 with fixed boxes, 100 trajectories × 161
  samples, τ_k = 0.5 k. Ours: one batched call; rtamt: one parsed specification (sampling period
  0.5 s) evaluated on each trajectory (parsing and list conversion not timed).
* ``section_v_single``: the same on one trajectory (latency).
* ``always_100_T=…``: G[0,100](y1 ≤ 3) on one signal of 10⁴, 10⁵, 10⁶ samples (τ_k = k);
  ``ns_per_sample`` shows the growth in T.
* ``always_100_nonuniform_T=100000``: the same with non-uniform τ (sparse-table path; rtamt's
  discrete-time monitor needs uniform sampling, so no peer).
* ``until_10_T=…``: (y1 ≥ −1) U_[0,10] (y1 ≥ 1) (paper until, sent to rtamt as
  ``φ₁ until[0,10] (φ₂ and φ₁)``).
* ``until_1000_T=100000``: the same with a 1001-sample window (ours O(T); rtamt's timed until
  costs O(W²) per sample, estimated from a 10-sample probe and skipped).

Every peer row also reports ``max_abs_diff`` between the two robustness arrays (finite entries;
infinite entries must coincide), so a fast wrong answer cannot pass unnoticed. rtamt is skipped
(and the row says so) when the linear extrapolation from the previous size exceeds 60 s.
Times are medians over ``repeats`` runs.
"""

from __future__ import annotations

import numpy as np

from hierstl.report import median_seconds
from hierstl.stl import RegionFunction, parse

PEER_BUDGET_S = 60.0

BOXES = {  # (lo, hi) in R^2
    "X": ((-1.0, -1.0), (11.0, 11.0)),
    "O": ((4.0, 3.0), (6.0, 7.0)),
    "S1": ((1.0, 7.0), (3.0, 9.0)),
    "S2": ((8.0, 1.0), (10.0, 3.0)),
}
SECTION_V = "G[0,inf)(X & !O) & F[0,35] G[0,5] S1 & F[50,75] S2"


def _region(lo, hi, name) -> RegionFunction:
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    return RegionFunction(A, [hi[0], -lo[0], hi[1], -lo[1]], name=name)


def _rtamt_box(lo, hi) -> str:
    return f"((ya >= {lo[0]}) and (ya <= {hi[0]}) and (yb >= {lo[1]}) and (yb <= {hi[1]}))"


def _section_v_rtamt() -> str:
    b = {k: _rtamt_box(*v) for k, v in BOXES.items()}
    return (
        f"(always(({b['X']}) and (not {b['O']}))) and "
        f"(eventually[0,35](always[0,5]({b['S1']}))) and (eventually[50,75]({b['S2']}))"
    )


def _median_time(fn, repeats: int) -> tuple[float, object]:
    """(seconds per call by the library's one timer, :func:`hierstl.report.median_seconds`; the
    value of the last call)."""
    last: list = [None]
    seconds = median_seconds(lambda: last.__setitem__(0, fn()), repeat=repeats)
    return seconds, last[0]


def _rtamt_spec(text: str, variables: tuple[str, ...], period: float = 1.0):
    import rtamt

    spec = rtamt.StlDiscreteTimeSpecification()
    for v in variables:
        spec.declare_var(v, "float")
    if period != 1.0:
        spec.set_sampling_period(period, "s", 0.1)
    spec.spec = text
    spec.parse()
    return spec


def _rtamt_eval(spec, data: dict) -> np.ndarray:
    return np.array([r for _, r in spec.evaluate(data)], dtype=float)


def _max_abs_diff(ours: np.ndarray, peer: np.ndarray) -> float:
    inf = np.isinf(ours) | np.isinf(peer)
    if not np.array_equal(ours[inf], peer[inf]):
        return float("inf")
    return float(np.max(np.abs(ours[~inf] - peer[~inf]), initial=0.0))


def _trajectories(B: int, T: int, rng: np.random.Generator) -> np.ndarray:
    """A path through S1 (20–32 s) and S2 (from 60 s) around O, plus ±0.4 uniform noise."""
    times = 0.5 * np.arange(T)
    way_t = [0, 20, 32, 42, 60, 80]
    way_y = np.array([[1, 1], [2, 8], [2, 8], [7, 8.5], [9, 2], [9, 2]], dtype=float)
    path = np.stack([np.interp(times, way_t, way_y[:, i]) for i in range(2)], axis=1)
    return path + rng.uniform(-0.4, 0.4, size=(B, T, 2))


def _row(name, ours_s, peer_s=None, diff=None, note="", **extra) -> dict:
    row = {"name": name, **extra, "ours_s": ours_s}
    if peer_s is not None:
        row.update(peer="rtamt 0.4.10", peer_s=peer_s, ratio=peer_s / ours_s, max_abs_diff=diff)
    elif note:
        row.update(peer="rtamt 0.4.10", peer_s=None, ratio=None)
    if note:
        row["note"] = note
    return row


def run() -> list[dict]:
    rng = np.random.default_rng(2024)
    rows: list[dict] = []

    # -- Section V formula -----------------------------------------------------------------
    regions = {k: _region(*v, k) for k, v in BOXES.items()}
    formula = parse(SECTION_V, regions)
    B, T = 100, 161
    times = 0.5 * np.arange(T)
    y = _trajectories(B, T, rng)
    ours_s, ours = _median_time(lambda: formula.robustness(y, times), 15)
    spec = _rtamt_spec(_section_v_rtamt(), ("ya", "yb"), period=0.5)
    data = [
        {"time": times.tolist(), "ya": y[b, :, 0].tolist(), "yb": y[b, :, 1].tolist()}
        for b in range(B)
    ]
    peer_s, peer = _median_time(lambda: np.stack([_rtamt_eval(spec, d) for d in data]), 3)
    rows.append(
        _row(
            "section_v_batch",
            ours_s,
            peer_s,
            _max_abs_diff(ours, peer),
            B=B,
            T=T,
            repeats="15/3",
            sat_at_0=int(np.sum(ours[:, 0] >= 0)),
        )
    )
    one_s, one = _median_time(lambda: formula.robustness(y[0], times), 31)
    peer1_s, peer1 = _median_time(lambda: _rtamt_eval(spec, data[0]), 7)
    rows.append(
        _row(
            "section_v_single", one_s, peer1_s, _max_abs_diff(one, peer1), B=1, T=T, repeats="31/7"
        )
    )

    # -- G[0,100] on long signals ------------------------------------------------------------
    always = parse("G[0,100] (y1 <= 3)")
    spec = _rtamt_spec("always[0,100](ya <= 3)", ("ya",))
    estimate = 0.0
    for T in (10**4, 10**5, 10**6):
        sig = rng.normal(size=T) * 2
        reps = 7 if T < 10**6 else 5
        ours_s, ours = _median_time(lambda sig=sig: always.robustness(sig), reps)
        extra = {"B": 1, "T": T, "ns_per_sample": 1e9 * ours_s / T}
        if estimate > PEER_BUDGET_S:
            rows.append(
                _row(
                    f"always_100_T={T}",
                    ours_s,
                    note=f"rtamt skipped: estimated {estimate:.0f} s > {PEER_BUDGET_S:.0f} s",
                    **extra,
                )
            )
            continue
        d = {"time": list(range(T)), "ya": sig.tolist()}
        peer_reps = 3 if T < 10**6 else 1
        peer_s, peer = _median_time(lambda d=d: _rtamt_eval(spec, d), peer_reps)
        estimate = 10 * peer_s
        rows.append(
            _row(
                f"always_100_T={T}",
                ours_s,
                peer_s,
                _max_abs_diff(ours, peer),
                repeats=f"{reps}/{peer_reps}",
                **extra,
            )
        )

    T = 10**5
    t_nonuniform = np.cumsum(rng.choice([0.5, 1.0, 1.5], size=T))
    sig = rng.normal(size=T) * 2
    ours_s, _ = _median_time(lambda: always.robustness(sig, t_nonuniform), 7)
    rows.append(
        _row(
            f"always_100_nonuniform_T={T}",
            ours_s,
            B=1,
            T=T,
            repeats="7",
            ns_per_sample=1e9 * ours_s / T,
            note="no peer: rtamt discrete time needs uniform sampling",
        )
    )

    # -- bounded until ---------------------------------------------------------------------
    until = parse("y1 >= -1 U[0,10] y1 >= 1")
    spec = _rtamt_spec("(ya >= -1) until[0,10] ((ya >= 1) and (ya >= -1))", ("ya",))
    for T in (10**4, 10**5):
        sig = rng.normal(size=T) * 2
        ours_s, ours = _median_time(lambda sig=sig: until.robustness(sig), 7)
        d = {"time": list(range(T)), "ya": sig.tolist()}
        peer_s, peer = _median_time(lambda d=d: _rtamt_eval(spec, d), 1 if T > 10**4 else 3)
        rows.append(
            _row(
                f"until_10_T={T}",
                ours_s,
                peer_s,
                _max_abs_diff(ours, peer),
                B=1,
                T=T,
                ns_per_sample=1e9 * ours_s / T,
            )
        )
    # long-window until: ours is O(T) for uniform sampling; rtamt's timed until is O(T·W²)
    until_long = parse("y1 >= -1 U[0,1000] y1 >= 1")
    T = 10**5
    sig = rng.normal(size=T) * 2
    ours_s, _ = _median_time(lambda: until_long.robustness(sig), 5)
    spec = _rtamt_spec("(ya >= -1) until[0,1000] ((ya >= 1) and (ya >= -1))", ("ya",))
    small = 10
    probe_s, _ = _median_time(
        lambda: _rtamt_eval(spec, {"time": list(range(small)), "ya": sig[:small].tolist()}), 1
    )
    estimate = probe_s * T / small
    rows.append(
        _row(
            f"until_1000_T={T}",
            ours_s,
            B=1,
            T=T,
            ns_per_sample=1e9 * ours_s / T,
            note=f"rtamt skipped: estimated {estimate:.0f} s > {PEER_BUDGET_S:.0f} s "
            f"(measured {probe_s:.2f} s on {small} samples)",
        )
    )
    return rows


if __name__ == "__main__":
    for r in run():
        print(r)
