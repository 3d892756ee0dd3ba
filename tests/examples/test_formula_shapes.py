"""The formula shapes of the every-formula chapter: every shape parses over the layout, and its
initial state lies in the workspace (outside the obstacle where the shape avoids it)."""

import numpy as np

from hierstl.examples.formula_shapes import LAYOUT, SHAPES, shape_regions
from hierstl.stl import parse


def test_every_shape_parses_over_the_layout_from_a_free_start():
    regions = shape_regions()
    assert set(regions) == set(LAYOUT)
    for name, (text, z0) in SHAPES.items():
        formula = parse(text, predicates=regions)
        assert formula.is_pnf, name
        start = np.array(z0)
        assert regions["X"].contains(start), name
        if "!O" in text:
            assert not regions["O"].contains(start), name
