"""Store the outputs of the last book build in the source notebooks (for authors, not for CI).

The book build executes every notebook once and myst-nb writes the executed copies to
``book/_build/jupyter_execute/``. After changing a notebook, build the book, look at the pages,
then store that run's outputs (what ``tests/book/test_stored_outputs.py`` compares later)::

    .venv/bin/python book/_ext/store_outputs.py book/section5.ipynb [more notebooks]

Only outputs and execution counts are copied, cell by cell; sources, cell ids and metadata of the
stored notebook are kept. A notebook whose code cells differ from the executed copy is refused.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

BOOK = Path(__file__).resolve().parents[1]
EXECUTED = BOOK / "_build" / "jupyter_execute"


def store(path: Path) -> None:
    """Copy the executed copy's outputs into the stored notebook at ``path``."""
    path = path.resolve()
    executed = EXECUTED / path.relative_to(BOOK)
    if not executed.is_file() or executed.stat().st_mtime < path.stat().st_mtime:
        raise SystemExit(f"{executed}: missing or older than {path.name}; build the book first")
    stored_nb = json.loads(path.read_text(encoding="utf-8"))
    executed_nb = json.loads(executed.read_text(encoding="utf-8"))
    stored = [c for c in stored_nb["cells"] if c["cell_type"] == "code"]
    ran = [c for c in executed_nb["cells"] if c["cell_type"] == "code"]
    if [("".join(c["source"])) for c in stored] != [("".join(c["source"])) for c in ran]:
        raise SystemExit(f"{path.name}: code cells differ from the executed copy; rebuild")
    for cell, result in zip(stored, ran, strict=True):
        cell["outputs"] = result["outputs"]
        cell["execution_count"] = result.get("execution_count")
    path.write_text(json.dumps(stored_nb, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    print(f"stored the outputs of {executed.relative_to(BOOK)} in {path.relative_to(BOOK)}")


if __name__ == "__main__":
    for name in sys.argv[1:]:
        store(Path(name))
