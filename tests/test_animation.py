"""Tests of hierstl.animation: frame counts, self-contained HTML, bad input."""

from __future__ import annotations

import base64
import io
import re
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from hierstl.animation import (
    active_tubes,
    animate_closed_loop,
    animate_run,
    frame_steps,
    offline_html,
)
from hierstl.sets import Polytope

T = 25
TIMES = 0.5 * np.arange(T)
Q = np.column_stack([np.linspace(1.0, 8.0, T), np.full(T, 2.0)])
Y = Q[None] + 0.1 * np.random.default_rng(0).standard_normal((6, T, 2))
REGIONS = {"X": Polytope.box([0.0, 0.0], [10.0, 5.0]), "S1": Polytope.box([7.0, 1.0], [9.0, 3.0])}
TUBES = [Polytope.box([q[0] - 1.0, 0.5], [9.5, 3.5]) for q in Q]

_FRAME = re.compile(r'frames\[(\d+)\] = "data:image/png;base64,([^"]*)"')


def _frames(html: str) -> list[bytes]:
    found = _FRAME.findall(html)
    assert [int(i) for i, _ in found] == list(range(len(found)))
    return [base64.b64decode(data.replace("\\\n", "")) for _, data in found]


@given(n=st.integers(2, 400), data=st.data())
def test_frame_steps_are_distinct_evenly_spread_and_cover_both_ends(n: int, data) -> None:
    frames = data.draw(st.integers(2, n))
    ks = frame_steps(n, frames)
    assert len(ks) == frames
    assert ks[0] == 0 and ks[-1] == n - 1
    assert all(b > a for a, b in zip(ks, ks[1:], strict=False))
    gaps = np.diff(ks)
    assert gaps.max() - gaps.min() <= 1  # evenly spread


@pytest.mark.parametrize("frames", [2, 7, 12])
def test_frame_count_equals_the_request_and_the_html_is_self_contained(frames: int) -> None:
    anim = animate_run(TIMES, Q, Y, tube_sets=TUBES, labels=["F[0,5] S1"], regions=REGIONS,
                       eps=0.5, frames=frames, dpi=30, figsize=(5.0, 3.5))
    assert anim.n_frames == frames
    images = _frames(anim.html)
    assert len(images) == frames
    assert all(img.startswith(b"\x89PNG") for img in images)
    assert re.search(r"https?://", anim.html) is None  # no script, stylesheet or font from a host
    assert all("src=" not in tag for tag in re.findall(r"<script[^>]*>", anim.html))
    assert anim._repr_html_() == anim.html
    bundle = anim._repr_mimebundle_()
    assert bundle["text/html"] == anim.html
    assert bundle["image/png"] == anim.poster and anim.poster.startswith(b"\x89PNG")
    # the poster is the last frame (re-rendered: compared as pictures, not bytes)
    poster, first, last = (np.asarray(Image.open(io.BytesIO(b)).convert("L"), dtype=float)
                           for b in (anim.poster, images[0], images[-1]))
    assert poster.shape == last.shape
    assert np.abs(poster - last).mean() < np.abs(poster - first).mean()
    # the cloud moves, so consecutive frames differ
    assert len(set(images)) == frames


def test_explicit_steps_and_the_closed_loop_reader() -> None:
    anim = animate_run(TIMES, Q, Y[0], frames=[0, 3, 24], dpi=30, figsize=(5.0, 3.5))
    assert anim.steps == (0, 3, 24)
    assert len(_frames(anim.html)) == 3
    result = SimpleNamespace(
        abstract=SimpleNamespace(times=TIMES, q=Q, tube_sets=tuple(TUBES),
                                 active=("F[0,5] S1",) * (T - 1)),
        concrete=SimpleNamespace(y=Y), eps=0.5)
    anim = animate_closed_loop(result, REGIONS, frames=5, dpi=30, figsize=(5.0, 3.5))
    assert anim.n_frames == 5 and len(_frames(anim.html)) == 5
    assert "5 frames" in str(anim)


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="frames: 30 frames asked for a run of 25"):
        animate_run(TIMES, Q, Y, frames=30)
    with pytest.raises(ValueError, match="at least 2"):
        frame_steps(10, 1)
    with pytest.raises(ValueError, match=r"frames\[1\] = 25"):
        animate_run(TIMES, Q, Y, frames=[0, 25])
    with pytest.raises(ValueError, match="q: expected shape"):
        animate_run(TIMES, Q[:-1], Y)
    with pytest.raises(ValueError, match="y: expected shape"):
        animate_run(TIMES, Q, Y[:, :-1])
    with pytest.raises(ValueError, match="tube_sets"):
        animate_run(TIMES, Q, Y, tube_sets=TUBES[:-1])
    with pytest.raises(ValueError, match="eps"):
        animate_run(TIMES, Q, Y, eps=-1.0)
    bad = Y.copy()
    bad[2, 4, 1] = np.nan
    with pytest.raises(ValueError, match=r"y: non-finite value \(NaN or infinite\) at index"):
        animate_run(TIMES, Q, bad)


def test_offline_html_removes_the_cdn_stylesheet_and_refuses_other_remote_references() -> None:
    html = ('<link rel="stylesheet"\nhref="https://cdn.example/fa.css">'
            '<button><i class="fa fa-play"></i></button>')
    out = offline_html(html)
    assert "http" not in out and "▶" in out
    with pytest.raises(ValueError, match="remote reference"):
        offline_html('<script src="https://cdn.example/x.js"></script>')


def test_active_tubes_keep_only_sets_that_contain_z_k() -> None:
    z = Q.copy()
    sets = list(TUBES)
    sets[3] = Polytope.box([50.0, 50.0], [51.0, 51.0])  # does not contain z_3: dropped
    sets[5] = None  # no set stored
    result = SimpleNamespace(abstract=SimpleNamespace(z=z, tube_sets=tuple(sets),
                                                      active=("a",) * 10 + ("b",) * (T - 11)))
    tubes = active_tubes(result)
    assert len(tubes) == T
    assert tubes[3] is None and tubes[5] is None
    assert tubes[0] == {"a": sets[0]} and tubes[12] == {"b": sets[12]}
    assert tubes[T - 1] == {"b": sets[T - 1]}  # the last label repeats for the final sample
    assert sum(t is None for t in tubes) == 2
