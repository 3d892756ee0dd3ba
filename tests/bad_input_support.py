"""What the bad-input tests share (they live next to the tests of each module:
``tests/**/test_bad_input_*.py``).

The project standard: bad input raises an exception of a documented type whose message names the
problem (argument, position, subformula, time step) — never a traceback from deep inside numpy,
never a silent wrong answer. Each test asserts the exception type and the fragments the message
must contain (plain substrings, not regular expressions), and :func:`expect` also checks that no
raw numpy/cvxpy message leaks through.
"""

from __future__ import annotations

import re
from contextlib import contextmanager

import numpy as np
import pytest

from hierstl.sets import Polytope

#: Fragments of messages that come from inside numpy / cvxpy / Python, not from hierstl.
LEAKS = (
    "gufunc signature",
    "could not convert string to float",
    "operands could not be broadcast",
    "objects cannot be broadcast",
    "Problem data contains NaN",
    "has no attribute",
    "must be real number, not",
    "expected non-negative integer",
    "index out of bounds",
)


#: Marker fragment of errors raised inside a *user's* callable: the message names the callable and
#: may quote what the user's code raised, so the leak check does not apply.
FAILED = "failed on inputs"


@contextmanager
def expect(exc_type, *fragments: str):
    """Expect ``exc_type`` whose message contains every fragment and no raw library message
    (unless the error is a user callable's own failure, which the message names and quotes)."""
    with pytest.raises(exc_type) as info:
        yield info
    msg = str(info.value)
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} missing from message: {msg!r}"
    if FAILED not in fragments:
        for leak in LEAKS:
            assert leak not in msg, f"library-internal message leaked: {msg!r}"


BOX = Polytope.box([-1.0, -1.0], [1.0, 1.0])
BOX3 = Polytope.box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
W = Polytope.box([-0.1, -0.1], [0.1, 0.1])
HALF_PLANE = Polytope(np.array([[1.0, 0.0]]), np.array([1.0]))


def f_sum(x, u, w):
    return x + u + w


def h_identity(x):
    return x


def culprit_named(message: str, root: str, subformulas: tuple[str, ...]) -> bool:
    """The message names one of ``subformulas`` and a time step *besides* the root label."""
    rest = message.replace(root, "")
    return any(s in rest for s in subformulas) and re.search(r"\b(step|k)\s*=?\s*\d", rest)


#: A run of 3 realizations over 5 samples, for the plotting and recording checks.
T_ = 5
TIMES = 0.5 * np.arange(T_)
YS = np.zeros((3, T_, 2))
QS = np.zeros((T_, 2))
US = np.zeros((3, T_ - 1, 2))
VS = np.zeros((T_ - 1, 2))
ERR = np.zeros((3, T_))
BOUNDS = ((-3.5, -3.5), (3.5, 3.5))
