"""Sphinx extension for the hierstl book: MathJax on every page, figures in every notebook.

* Sphinx adds MathJax only to pages whose body contains math. Chapter titles with math appear in
  the navigation of *every* page (including the generated index, module index and search pages),
  so without ``set_html_assets_policy("always")`` the navigation would show raw TeX there. The
  MathJax loaded is the local copy of ``sphinx-mathjax-offline``; nothing is fetched from another
  host.
* The kernels that execute the notebooks inherit this process's environment. A caller's
  ``MPLBACKEND=Agg`` (the Makefile exports it for the tests and ``make figures``) would make
  ``pyplot`` figures silently vanish from the executed notebooks, and the pages would lose them.
  The build therefore sets the inline backend for the kernels, for every chapter at once (not a
  ``%matplotlib inline`` in some notebooks). Figures of ``hierstl.plotting`` render under any
  backend (``DisplayFigure._repr_png_``).
* Each build measures the Section V timings once (:func:`hierstl.report.build_timings`): the
  previous build's measurement is deleted when the configuration is read, before any notebook
  runs, so the first chapter that quotes a timing measures it and every later one reads it.
"""

from __future__ import annotations

import os
from typing import Any

#: matplotlib's backend for kernels executing the book (IPython's own default in a kernel).
KERNEL_MPLBACKEND = "module://matplotlib_inline.backend_inline"


def _kernel_environment(app: Any, config: Any) -> None:
    os.environ["MPLBACKEND"] = KERNEL_MPLBACKEND
    from hierstl.report import clear_build_timings

    clear_build_timings()


def setup(app: Any) -> dict[str, Any]:
    app.set_html_assets_policy("always")
    app.connect("config-inited", _kernel_environment)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
