"""Sphinx extension for the hierstl book: load MathJax (and other assets) on every page.

Sphinx adds MathJax only to pages whose body contains math. Chapter titles with math appear in
the navigation of *every* page (including the generated index, module index and search pages),
so without this the navigation would show raw TeX there. The MathJax loaded is the local copy of
``sphinx-mathjax-offline``; nothing is fetched from another host.
"""

from __future__ import annotations

from typing import Any


def setup(app: Any) -> dict[str, Any]:
    app.set_html_assets_policy("always")
    return {"parallel_read_safe": True, "parallel_write_safe": True}
