"""Run every benchmark module ``benchmarks/bench_*.py`` and write ``benchmarks/results.json``.

Each module exposes ``run() -> list[dict]``; every row has at least ``name``, ``ours_s`` (median
seconds), and where a peer was measured in the same run, ``peer``, ``peer_s`` and ``ratio``
(peer time / our time). Rows may carry extra fields (sizes, paper figures) that are printed too.
"""

from __future__ import annotations

import importlib.util
import json
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def main(argv: list[str]) -> int:
    selected = set(argv)
    results: dict[str, list[dict]] = {}
    for path in sorted(HERE.glob("bench_*.py")):
        if selected and path.stem not in selected:
            continue
        print(f"== {path.stem}", flush=True)
        rows = _load(path).run()
        results[path.stem] = rows
        keys: list[str] = []
        for row in rows:
            keys += [k for k in row if k not in keys]
        print(" | ".join(keys))
        for row in rows:
            print(" | ".join(_fmt(row.get(k, "")) for k in keys), flush=True)
    machine = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "system": platform.platform(),
    }
    out = {"machine": machine, "results": results}
    (HERE / "results.json").write_text(json.dumps(out, indent=2))
    print(f"wrote {HERE / 'results.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
