"""Run a snippet in a child Python under an address-space limit and a timeout, so that a
regression of a memory- or time-hungry case fails the test instead of taking the machine down."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

PRELUDE = """
import resource
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
"""


def run_limited(code: str, *, gib: float = 3.0, timeout: float = 60.0) -> str:
    """Run ``code`` in a child interpreter limited to ``gib`` GiB of address space; its stdout
    (the test fails if it exits non-zero or times out)."""
    limit = int(gib * 2**30)
    src = PRELUDE.format(limit=limit) + textwrap.dedent(code)
    env = dict(os.environ)
    try:
        done = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True,
                              timeout=timeout, env=env, check=False)
    except subprocess.TimeoutExpired as exc:  # pragma: no cover - the regression case
        raise AssertionError(f"did not finish within {timeout} s") from exc
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout
