"""The rtamt cross-check of the STL chapter: boxes as rtamt formulas, robustness by rtamt.

rtamt is the peer the STL chapter compares :mod:`hierstl.stl.semantics` against; it is imported
only when :func:`rtamt_robustness` is called.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["rtamt_box_formula", "rtamt_robustness"]


def rtamt_box_formula(boxes: Mapping[str, tuple[Sequence[float], Sequence[float]]],
                      variables: tuple[str, str] = ("ya", "yb")) -> dict[str, str]:
    """rtamt text of each box ``name -> ((lo1, lo2), (hi1, hi2))`` as four comparisons.

    Parameters
    ----------
    boxes : Mapping of str to (lo, hi)
        Lower and upper corners of each box by name.
    variables : tuple of str, default ("ya", "yb")
        The rtamt names of the two signal components.

    Returns
    -------
    dict of str to str
        The rtamt formula text of each box.
    """
    a, b = variables
    return {name: f"(({a} >= {lo[0]}) and ({a} <= {hi[0]}) and ({b} >= {lo[1]}) and "
                  f"({b} <= {hi[1]}))" for name, (lo, hi) in boxes.items()}


def rtamt_robustness(spec_text: str, signals: Any, times: Any, *,
                     variables: tuple[str, str] = ("ya", "yb"),
                     sampling_period: float | None = None) -> np.ndarray:
    """Robustness of every 2-D signal from every sample by rtamt (the STL chapter's peer).

    Parameters
    ----------
    spec_text
        An rtamt discrete-time specification over the two ``variables``.
    signals
        ``(B, T, 2)`` (or ``(T, 2)``) signals.
    times
        ``(T,)`` sample times.
    variables
        The rtamt names of the two signal components.
    sampling_period
        Declared to rtamt (in seconds) when the times are not ``0, 1, 2, …``.

    Returns
    -------
    numpy.ndarray
        ``(B, T)`` robustness values.

    Raises
    ------
    ValueError
        If ``signals`` is not of shape ``(B, T, 2)`` or ``(T, 2)`` with ``T`` matching ``times``.
    """
    import rtamt

    y = np.asarray(signals, dtype=float)
    if y.ndim == 2:
        y = y[None]
    t = np.asarray(times, dtype=float)
    if y.ndim != 3 or y.shape[2] != 2 or y.shape[1] != t.size:
        raise ValueError(f"signals: expected shape (B, {t.size}, 2), got {np.shape(signals)}")
    spec = rtamt.StlDiscreteTimeSpecification()
    for v in variables:
        spec.declare_var(v, "float")
    if sampling_period is not None:
        spec.set_sampling_period(sampling_period, "s", 0.1)
    spec.spec = spec_text
    spec.parse()
    return np.array([[r for _, r in spec.evaluate({"time": list(t), variables[0]: list(s[:, 0]),
                                                  variables[1]: list(s[:, 1])})] for s in y])
