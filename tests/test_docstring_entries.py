"""The shared docstring entries (:mod:`hierstl._docstrings`)."""

from __future__ import annotations

import pytest

from hierstl._docstrings import docstring_entries

ENTRIES = {"xy": "x : float\n    The abscissa.\ny : float\n    The ordinate."}


def test_a_key_line_becomes_the_entry_indented_like_it():
    @docstring_entries(ENTRIES)
    def f(x, y):
        """Sum.

        Parameters
        ----------
        {xy}
        """

    assert "        x : float\n            The abscissa.\n        y : float\n" in f.__doc__
    assert "{xy}" not in f.__doc__


def test_other_lines_and_inline_braces_are_left_alone():
    @docstring_entries(ENTRIES)
    def f():
        """The set {x : x > 0} and a line with ``{xy}`` inside text stay."""

    assert f.__doc__ == """The set {x : x > 0} and a line with ``{xy}`` inside text stay."""


def test_a_misspelt_key_fails_when_the_module_is_imported():
    with pytest.raises(KeyError, match="yx"):

        @docstring_entries(ENTRIES)
        def f():
            """Sum.

            {yx}
            """


def test_no_docstring_is_left_as_is():
    def f():
        pass

    assert docstring_entries(ENTRIES)(f) is f and f.__doc__ is None
