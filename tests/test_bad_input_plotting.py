"""Bad input to hierstl.plotting.

Every refusal is a clear error naming the problem (shared helpers: ``tests/bad_input_support.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from bad_input_support import BOUNDS, BOX3, ERR, QS, T_, TIMES, US, VS, YS, expect

from hierstl import plotting


@pytest.mark.parametrize(
    ("call", "exc", "fragments"),
    [
        (lambda: plotting.fig1_workspace({}, np.zeros((3, T_, 3)), QS), ValueError,
         ("y: expected shape (B, T, 2)",)),
        (lambda: plotting.fig1_workspace({}, YS, np.zeros((T_ + 1, 2))), ValueError,
         ("q: has 6 samples, expected 5",)),
        (lambda: plotting.fig1_workspace({"X": 3}, YS, QS), TypeError, ("regions['X']",)),
        (lambda: plotting.fig1_workspace({"X": BOX3}, YS, QS), ValueError,
         ("regions['X']", "2-D")),
        (lambda: plotting.fig2_components(TIMES[:-1], YS, QS, {}), ValueError,
         ("y: has 5 samples, expected 4",)),
        (lambda: plotting.fig2_components(TIMES, YS, QS, {"a": (3, 1)}), ValueError,
         ("windows['a']",)),
        (lambda: plotting.fig3_error(TIMES, np.full((3, T_), np.nan), 0.6), ValueError,
         ("err: non-finite value (NaN or infinite) at index (0, 0)",)),
        (lambda: plotting.fig3_error(TIMES, ERR, "a"), TypeError, ("eps: expected a number",)),
        (lambda: plotting.fig3_error(TIMES, ERR, -0.6), ValueError, ("eps: expected a positive",)),
        (lambda: plotting.fig4_inputs(TIMES, np.zeros((3, T_, 2)), VS, BOUNDS, BOUNDS),
         ValueError, ("u: has 5 samples, expected 4",)),
        (lambda: plotting.fig4_inputs(TIMES, US, np.zeros((T_, 2)), BOUNDS, BOUNDS), ValueError,
         ("v: has 5 samples, expected 4",)),
        (lambda: plotting.fig4_inputs(TIMES, US, VS, 3, BOUNDS), TypeError, ("U_bounds",)),
        (lambda: plotting.fig4_inputs(np.array([0, 1, 1, 2, 3.0]), US, VS, BOUNDS, BOUNDS),
         ValueError, ("times: not strictly increasing at step 2",)),
        (lambda: plotting.fig_example41({"a": "x"}, {}), TypeError, ("computed['a']",)),
        (lambda: plotting.fig_example41({"a": -1.0}, {}), ValueError, ("computed['a']",)),
        (lambda: plotting.save_figure(3, "x", "unused"), TypeError, ("fig",)),
    ],
)
def test_plotting_mismatched_arrays(call, exc, fragments):
    with expect(exc, *fragments):
        call()


def test_save_figure_paths(tmp_path):
    fig = plotting.fig3_error(TIMES, ERR, 0.6)
    (tmp_path / "file").write_text("")
    with expect(NotADirectoryError, "directory", "is not a directory"):
        plotting.save_figure(fig, "x", tmp_path / "file" / "sub")
    with expect(ValueError, "stem", "bare file name"):
        plotting.save_figure(fig, "a/b", tmp_path)
