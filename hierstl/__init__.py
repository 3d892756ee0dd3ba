"""hierstl: hierarchical control of uncertain discrete-time systems under STL specifications.

A companion library to P. Yu and D. V. Dimarogonas, *Hierarchical control for uncertain
discrete-time nonlinear systems under signal temporal logic specifications*.

Layers (imports only go downwards; ``docs/ARCHITECTURE.md`` has the full map):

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

Shared argument checks are in :mod:`hierstl._validation`; the HTML rich display of reports in
:mod:`hierstl._html`.
"""

__version__ = "0.1.0"
