"""hierstl: hierarchical control of uncertain discrete-time systems under STL specifications.

A companion library to P. Yu and D. V. Dimarogonas, *Hierarchical control for uncertain
discrete-time nonlinear systems under signal temporal logic specifications*.

Layers (imports only go downwards):

* :mod:`hierstl.stl` — STL syntax, parser, Boolean and robust semantics, tightening φ^ε;
* :mod:`hierstl.sets` — polytopes, unions, balls, controlled predecessors, invariant sets;
* :mod:`hierstl.systems`, :mod:`hierstl.interface`, :mod:`hierstl.relation` — Σ, Σ′, u_v and the
  checks of Definitions 3.1–3.3 and Theorem 3.1;
* :mod:`hierstl.ttlt` — the tube-based temporal logic tree and its online synthesis;
* :mod:`hierstl.hierarchy` — Algorithms 1 and 2 and the closed loop;
* :mod:`hierstl.examples`, :mod:`hierstl.plotting`, :mod:`hierstl.recording`, the command line.
"""

__version__ = "0.1.0"
