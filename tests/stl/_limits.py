"""An address-space cap for the duration of a test, so that a regression of a memory-hungry case
raises MemoryError at once instead of waking the kernel's OOM killer on a shared machine."""

from __future__ import annotations

import contextlib
import resource
from collections.abc import Iterator


def _address_space() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0  # pragma: no cover - not Linux


@contextlib.contextmanager
def memory_cap(extra_gib: float = 1.0) -> Iterator[None]:
    """Cap the address space at its current size plus ``extra_gib`` GiB while the block runs."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = _address_space() + int(extra_gib * 2**30)
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
