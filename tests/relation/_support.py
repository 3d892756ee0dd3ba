"""What the tests of :mod:`hierstl.relation` share: Example 4.1 as plain callables, the
identity simulation function, an independent replay of admissibility witnesses, an HTML parser.
"""

import math

import numpy as np

from hierstl.examples import example41_systems
from hierstl.interface import ControlInterface
from hierstl.relation import NormSimulationFunction
from hierstl.systems import AbstractSystem, ConcreteSystem

V_ID = NormSimulationFunction.identity(2)
SQ2 = math.sqrt(2)


def ex41_callables(K=2.5):
    """Example 4.1 as plain callables (no affine structure: forces the search path)."""
    con, ab, _ = example41_systems()
    c2 = ConcreteSystem(lambda x, u, w: 3 * x + u + w, lambda x: x, con.U, con.W, 2, 2, 2, 2)
    a2 = AbstractSystem(lambda z, v: 3 * z + v, lambda z: z, ab.V, 2, 2, 2)
    itf = ControlInterface(lambda v, x, z: v - K * (x - z), 2, 2, 2, 2)
    return c2, a2, itf


def resim_u(wit, K, v_radius, eps):
    """Independent replay of an Example 4.1 admissibility witness."""
    assert np.linalg.norm(wit.x - wit.z) <= eps + 1e-9
    assert np.linalg.norm(wit.v) <= v_radius + 1e-9
    return np.linalg.norm(wit.v - K * (wit.x - wit.z))


def html_cells(markup):
    """Text of every table cell, and whether every opened tag was closed (a small parser)."""
    from html.parser import HTMLParser

    class Cells(HTMLParser):
        def __init__(self):
            super().__init__()
            self.stack, self.cells, self.balanced = [], [], True

        def handle_starttag(self, tag, attrs):
            self.stack.append(tag)
            if tag in ("td", "th"):
                self.cells.append("")

        def handle_endtag(self, tag):
            self.balanced &= bool(self.stack) and self.stack.pop() == tag

        def handle_data(self, data):
            if self.stack and self.stack[-1] in ("td", "th"):
                self.cells[-1] += data

    p = Cells()
    p.feed(markup)
    return p.cells, p.balanced and not p.stack
