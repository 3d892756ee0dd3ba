"""Tests of hierstl.recording: the .rrd is read back with rerun's own reader and compared."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
from rerun.chunk import RrdReader

from hierstl.recording import record_run

B, T = 5, 13


def read_back(path) -> dict[str, dict[str, list]]:
    """entity -> column -> list of row values, rows sorted by the ``step`` timeline if present.

    Static data (styles, outlines) is keyed ``"<entity> static"``.
    """
    rows: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        data = chunk.to_record_batch().to_pydict()
        key = chunk.entity_path + (" static" if chunk.is_static else "")
        for column, values in data.items():
            if column != "rerun.controls.RowId":
                rows[key][column].extend(values)
    out = {}
    for entity, cols in rows.items():
        if "step" in cols:
            order = np.argsort(cols["step"], kind="stable")
            cols = {c: [vals[i] for i in order] for c, vals in cols.items()}
        out[entity] = dict(cols)
    return out


@pytest.fixture
def run(tmp_path):
    rng = np.random.default_rng(1)
    times = 0.5 * np.arange(T)
    q = np.cumsum(rng.normal(size=(T, 2)), axis=0)
    y = q + 0.2 * rng.normal(size=(B, T, 2))
    v = rng.uniform(-2.2, 2.2, size=(T - 1, 2))
    u = v + rng.uniform(-1, 1, size=(B, T - 1, 2))
    err = np.linalg.norm(y - q, axis=-1)
    box = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    regions = {"X": 5 * box - 1, "O": box + 1, "S1": box + 3}
    tubes = [None if k % 4 == 3 else {"S1": box + 3 - 0.1 * k, "S2": box} if k % 2 else box * k
             for k in range(T)]
    info = record_run(tmp_path / "logs" / "run.rrd", times, regions, q, y, u, v, err, tubes,
                      eps=0.6, recording_id="test-run")
    return info, times, regions, q, y, u, v, err, tubes


def test_recording_is_one_store_with_our_ids(run):
    info = run[0]
    assert info.path.is_file()
    reader = RrdReader(str(info.path))
    (entry,) = reader.recordings()
    assert entry.application_id == "hierstl"
    assert entry.recording_id == "test-run"
    (layout,) = reader.blueprints()  # the default viewer layout
    assert layout.application_id == "hierstl"
    assert (info.n_steps, info.n_realizations) == (T, B)


def test_time_axis_is_seconds_and_positions_match(run):
    info, times, regions, q, y, u, v, err, tubes = run
    data = read_back(info.path)
    q_rows = data["/workspace/q"]
    seconds = np.array([d.total_seconds() for d in q_rows["time"]])
    np.testing.assert_allclose(seconds, times, atol=1e-9)
    assert q_rows["step"] == list(range(T))
    np.testing.assert_allclose(np.array(q_rows["Points2D:positions"])[:, 0], q, rtol=1e-6)
    y_rows = np.array(data["/workspace/y"]["Points2D:positions"])  # (T, B, 2)
    np.testing.assert_allclose(y_rows, y.transpose(1, 0, 2), rtol=1e-6, atol=1e-6)
    (q_path,) = data["/workspace/q_path static"]["LineStrips2D:strips"][0]
    np.testing.assert_allclose(q_path, q, rtol=1e-6)
    assert len(data["/workspace/y_paths static"]["LineStrips2D:strips"][0]) == B


def test_scalars_match_errors_and_inputs(run):
    info, times, regions, q, y, u, v, err, tubes = run
    data = read_back(info.path)
    np.testing.assert_allclose(np.array(data["/error/norm"]["Scalars:scalars"]), err.T)
    np.testing.assert_allclose(np.array(data["/error/max"]["Scalars:scalars"])[:, 0],
                               err.max(axis=0))
    np.testing.assert_allclose(np.array(data["/error/eps"]["Scalars:scalars"])[:, 0], 0.6)
    (names,) = data["/error/norm static"]["SeriesLines:names"]
    assert names == [f"realization {b}" for b in range(B)]
    for i in range(2):
        u_rows = data[f"/inputs/u{i + 1}"]
        assert len(u_rows["step"]) == T - 1
        np.testing.assert_allclose(np.array(u_rows["Scalars:scalars"]), u[:, :, i].T)
        seconds = np.array([d.total_seconds() for d in u_rows["time"]])
        np.testing.assert_allclose(seconds, times[:-1], atol=1e-9)
        np.testing.assert_allclose(np.array(data[f"/inputs/v{i + 1}"]["Scalars:scalars"])[:, 0],
                                   v[:, i])


def test_regions_and_tubes_are_closed_outlines(run):
    info, times, regions, q, y, u, v, err, tubes = run
    data = read_back(info.path)
    for name, verts in regions.items():
        (strips,) = data[f"/workspace/{name} static"]["LineStrips2D:strips"]
        (strip,) = strips
        np.testing.assert_allclose(strip, np.vstack([verts, verts[:1]]))
    tube_rows = data["/workspace/tubes"]
    for k, entry in enumerate(tubes):
        labels = tube_rows["LineStrips2D:labels"][k]
        strips = tube_rows["LineStrips2D:strips"][k]
        if entry is None:
            assert strips == [] and labels == []
        elif isinstance(entry, dict):
            assert labels == ["S1", "S2"]
            np.testing.assert_allclose(strips[0][:-1], entry["S1"], atol=1e-6)
        else:
            assert labels == ["tube"]
            np.testing.assert_allclose(strips[0][:-1], entry, atol=1e-6)


def test_errors_default_to_the_output_distance(tmp_path, run):
    _, times, regions, q, y, u, v, err, _ = run
    info = record_run(tmp_path / "b.rrd", times, regions, q, y, u, v)
    data = read_back(info.path)
    np.testing.assert_allclose(np.array(data["/error/norm"]["Scalars:scalars"]), err.T,
                               rtol=1e-12)
    assert "/workspace/tubes" not in data and "/error/eps" not in data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"y": np.zeros((B, T - 1, 2))}, r"y: expected shape \(·, 13, 2\)"),
        ({"u": np.zeros((B + 1, T - 1, 2))}, r"u: expected shape \(5, 12, ·\)"),
        ({"times": np.zeros(T)}, "times: not strictly increasing at step 1"),
        ({"tubes": [None] * 3}, r"tubes: expected one entry per step \(13\), got 3"),
        ({"tubes": [object()] * T}, r"tubes\[0\]\['tube'\]: cannot outline"),
        ({"eps": -1.0}, "eps: expected a positive precision"),
    ],
)
def test_bad_input_is_named(tmp_path, run, change, message):
    _, times, regions, q, y, u, v, err, _ = run
    kwargs = {"times": times, "regions": regions, "q": q, "y": y, "u": u, "v": v}
    kwargs.update(change)
    with pytest.raises((ValueError, TypeError), match=message):
        record_run(tmp_path / "bad.rrd", **kwargs)
    assert not (tmp_path / "bad.rrd").exists()


def test_nan_is_reported_with_its_index(tmp_path, run):
    _, times, regions, q, y, u, v, err, _ = run
    y = y.copy()
    y[2, 7, 0] = np.inf
    message = r"y: non-finite value \(NaN or infinite\) at index \(2, 7, 0\)"
    with pytest.raises(ValueError, match=message):
        record_run(tmp_path / "nan.rrd", times, regions, q, y, u, v)
