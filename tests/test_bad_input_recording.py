"""Bad input to hierstl.recording.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOX, QS, T_, TIMES, US, VS, YS, expect

from hierstl.recording import record_run


@pytest.mark.parametrize(
    ("change", "exc", "fragments"),
    [
        ({"q": np.zeros((T_ + 1, 2))}, ValueError, ("q: expected shape (5, 2)",)),
        ({"u": np.zeros((3, T_, 2))}, ValueError, ("u: expected shape (3, 4, ·)",)),
        ({"u": np.zeros((2, T_ - 1, 2))}, ValueError, ("u: expected shape (3, 4, ·)",)),
        ({"v": np.zeros((T_, 2))}, ValueError, ("v: expected shape (4, ·)",)),
        ({"errors": np.zeros((2, T_))}, ValueError, ("errors: expected shape (3, 5)",)),
        ({"tubes": [None] * 2}, ValueError, ("tubes: expected one entry per step (5)",)),
        ({"tubes": [3] * T_}, TypeError, ("tubes[0]['tube']",)),
        ({"regions": {"X": 3}}, TypeError, ("regions['X']",)),
        ({"regions": [1, 2]}, TypeError, ("regions: expected a mapping",)),
        ({"times": np.array([0, 1, 1, 2, 3.0])}, ValueError, ("times: not strictly increasing",)),
        ({"eps": -1}, ValueError, ("eps: expected a positive precision",)),
        ({"eps": "a"}, TypeError, ("eps: expected a number",)),
        (
            {"y": np.full((3, T_, 2), np.nan)},
            ValueError,
            ("y: non-finite value (NaN or infinite) at index",),
        ),
    ],
)
def test_record_run_mismatched_arrays(tmp_path, change, exc, fragments):
    args = {"path": tmp_path / "r.rrd", "times": TIMES, "regions": {"X": BOX}, "q": QS, "y": YS,
            "u": US, "v": VS}
    args.update(change)
    with expect(exc, *fragments):
        record_run(**args)
    assert not (tmp_path / "r.rrd").exists()


def test_record_run_paths(tmp_path):
    with expect(IsADirectoryError, "path", "is a directory"):
        record_run(tmp_path, TIMES, {}, QS, YS, US, VS)
    (tmp_path / "file").write_text("")
    with expect(NotADirectoryError, "path", "is not a directory"):
        record_run(tmp_path / "file" / "r.rrd", TIMES, {}, QS, YS, US, VS)


# ================================================================================================
# hierstl.cli
# ================================================================================================
