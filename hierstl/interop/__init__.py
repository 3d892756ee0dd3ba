"""Interoperability with other STL tools (top layer: may import every other layer).

* :mod:`hierstl.interop.stlpy` — stlpy 0.3.0's formulas, systems and benchmark scenarios through
  the hierarchy (:func:`~hierstl.interop.stlpy.from_stlpy`,
  :func:`~hierstl.interop.stlpy.system_from_stlpy`, :func:`~hierstl.interop.stlpy.run_scenario`),
  and two drop-in stlpy solvers (:class:`~hierstl.interop.stlpy.HierarchicalSolver`,
  :class:`~hierstl.interop.stlpy.HighsMICPSolver`).

stlpy is imported lazily (only when one of these functions is called), so ``import
hierstl.interop`` works without it.
"""

# the tools live in their submodules (hierstl.interop.stlpy): nothing to import from here
__all__ = []
