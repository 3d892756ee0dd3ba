"""hierstl: hierarchical control of uncertain discrete-time systems under STL specifications.

A companion library to P. Yu and D. V. Dimarogonas, *Hierarchical control for uncertain
discrete-time nonlinear systems under signal temporal logic specifications*.

The workflow in a few names (``import hierstl`` is cheap: each name loads its module on first
use, PEP 562)::

    import numpy as np
    import hierstl as hs

    phi = hs.parse("G[0,inf) (y1 <= 9) & F[0,20] (y1 >= 5)")    # hierstl.stl
    box = hs.Polytope.box
    one = np.eye(1)
    concrete = hs.ConcreteSystem.from_affine(hs.AffineDynamics(A=one, B=one, E=one),
                                             box([-2], [2]), box([-0.1], [0.1]))   # Σ, Eq. (1)
    abstract = hs.AbstractSystem.from_affine(hs.AffineDynamics(A=one, B=one),
                                             box([-1], [1]))                       # Σ′, Eq. (3)
    design = hs.design_interface(concrete, abstract, eps=0.5)     # Remark 3.2 (one SDP)
    report = hs.check_relation(concrete, abstract, design.interface, eps=0.5)   # Def. 3.3
    tree = hs.initialize(abstract, phi, eps=0.5)                  # Algorithm 1
    ctrl = hs.HierarchicalController(tree, concrete, abstract, design.interface)
    run = hs.closed_loop(ctrl, [0.0], 25, eps=0.5, formula=phi)   # Algorithm 2

    scenario = hs.section5()                                      # the paper's Section V

The public face (``dir(hierstl)``): the formula (:func:`parse`, :class:`Formula`); the sets
(:class:`Polytope`, :class:`Ball`, :class:`PolytopeUnion`, :class:`Approximation`) and the affine
record :class:`AffineDynamics`; the systems (:class:`ConcreteSystem`, :class:`AbstractSystem`) and
interfaces (:class:`AffineInterface`, :class:`ControlInterface`); the relation checks
(:func:`check_relation`, :func:`check_theorem31`, :func:`check_admissibility`,
:func:`check_simulation_function`, :class:`Verdict`) and the design (:func:`design_interface`,
:func:`design_min_epsilon`); the hierarchy (:func:`initialize`, :class:`HierarchicalController`,
:func:`closed_loop`); the paper's scenarios (:func:`section5`, :func:`example41`,
:class:`Scenario`); and :class:`HierstlError`, the base of every exception the library raises.
Each is the object of the module that defines it (``hierstl.closed_loop is
hierstl.hierarchy.closed_loop``); the subpackages (``hierstl.sets``, ``hierstl.ttlt``, …) load the
same way.

Layers (imports only go downwards; ``docs/ARCHITECTURE.md`` has the full map):

* :mod:`hierstl.errors`, :mod:`hierstl._validation`, :mod:`hierstl._html` — every exception,
  the shared argument checks, the HTML rich display;
* :mod:`hierstl.stl` — STL syntax, parser, Boolean and robust semantics, tightening φ^ε;
* :mod:`hierstl.sets` — polytopes, unions, balls, the affine record
  :class:`~hierstl.sets.affine.AffineDynamics`, controlled predecessors, invariant sets;
* :mod:`hierstl.simulation`, :mod:`hierstl.systems`, :mod:`hierstl.interface` — the time loop,
  Σ, Σ′ and u_v;
* :mod:`hierstl.relation` (one module per definition: Defs. 3.1–3.3, Theorem 3.1) and
  :mod:`hierstl.design` (SDP interface design);
* :mod:`hierstl.ttlt` — the tube-based temporal logic tree and its online synthesis;
* :mod:`hierstl.hierarchy` — Algorithms 1 and 2 and the closed loop (:mod:`hierstl.milp`: a
  second backend);
* :mod:`hierstl.examples` (the paper's systems, scenarios and claim reports),
  :mod:`hierstl.plotting`, :mod:`hierstl.recording`, the command line.

The package root sits outside the layers: it imports nothing of hierstl when it runs, so it is
in no import cycle and no module inside the package imports from it.
"""

# ruff: noqa: F401 -- the TYPE_CHECKING imports below are re-exports for static tools

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Name of the public face → the module that defines it. ``__all__`` (below) is built from it, and
#: the ``TYPE_CHECKING`` block imports exactly these names from exactly these modules (a test
#: compares the two). The API page documents the face on each defining module's page only
#: (``book/api/hierstl.md`` ignores ``__all__``).
_FACE: dict[str, str] = {
    "parse": "hierstl.stl",
    "Formula": "hierstl.stl",
    "Polytope": "hierstl.sets",
    "Ball": "hierstl.sets",
    "PolytopeUnion": "hierstl.sets",
    "Approximation": "hierstl.sets",
    "AffineDynamics": "hierstl.sets.affine",
    "ConcreteSystem": "hierstl.systems",
    "AbstractSystem": "hierstl.systems",
    "AffineInterface": "hierstl.interface",
    "ControlInterface": "hierstl.interface",
    "check_relation": "hierstl.relation",
    "check_theorem31": "hierstl.relation",
    "check_admissibility": "hierstl.relation",
    "check_simulation_function": "hierstl.relation",
    "Verdict": "hierstl.relation",
    "design_interface": "hierstl.design",
    "design_min_epsilon": "hierstl.design",
    "initialize": "hierstl.hierarchy",
    "HierarchicalController": "hierstl.hierarchy",
    "closed_loop": "hierstl.hierarchy",
    "section5": "hierstl.examples",
    "example41": "hierstl.examples",
    "Scenario": "hierstl.examples",
    "HierstlError": "hierstl.errors",
}

#: ``from hierstl import *`` gives the workflow: the names of the face, in the table's order.
__all__ = list(_FACE)

if TYPE_CHECKING:  # what static tools see (re-exports); nothing of this runs
    from hierstl.design import design_interface, design_min_epsilon
    from hierstl.errors import HierstlError
    from hierstl.examples import Scenario, example41, section5
    from hierstl.hierarchy import HierarchicalController, closed_loop, initialize
    from hierstl.interface import AffineInterface, ControlInterface
    from hierstl.relation import (
        Verdict,
        check_admissibility,
        check_relation,
        check_simulation_function,
        check_theorem31,
    )
    from hierstl.sets import Approximation, Ball, Polytope, PolytopeUnion
    from hierstl.sets.affine import AffineDynamics
    from hierstl.stl import Formula, parse
    from hierstl.systems import AbstractSystem, ConcreteSystem


def __getattr__(name: str) -> Any:
    """A name of the public face or a public submodule, imported on first use (PEP 562)."""
    if name in _FACE:
        value = getattr(importlib.import_module(_FACE[name]), name)
    elif not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module 'hierstl' has no attribute {name!r}")
    globals()[name] = value  # the next access is a plain attribute
    return value


def __dir__() -> list[str]:
    import pkgutil

    modules = {m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_")}
    dunders = {g for g in globals() if g.startswith("__")}
    return sorted({*dunders, *_FACE, *modules})
