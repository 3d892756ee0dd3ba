"""Imported by the forkserver of the job processes (:data:`hierstl.campaign.run.KIND_PRELOAD`):
runs one tiny closed loop so that the compiled kernels (Numba's on-disk cache) and the lazily
imported modules are loaded once per worker, in the server every job is forked from, instead of
once per job (measured: about 0.4 s of every unicycle job on a loaded 2-core machine).

A failure here only costs that time again in every job; it is never raised.
"""

from __future__ import annotations

try:
    from hierstl.campaign.kinds import closed_loop_job

    closed_loop_job("unicycle", seed=0, n_runs=1)
except Exception:  # pragma: no cover - warm-up is an optimization only
    pass
