"""Campaigns: grids of jobs run on Dask, one row per job in a Delta Lake table.

A campaign is a TOML grid (:mod:`~hierstl.campaign.grid`: a job kind, fixed parameters and
swept ones) expanded to jobs with stable keys, run on a ``dask.distributed`` cluster
(:mod:`~hierstl.campaign.run`: a LocalCluster by default or any scheduler address; each job in
its own process with a time limit, so that a crash or a hang ends only that job), written as a
table (:mod:`~hierstl.campaign.table`: a Delta Lake table that only ever grows, one commit per
batch, read back by :func:`~hierstl.campaign.table.read_table` as a tidy frame of the newest
row per job) and shown as success rate and time per group (:mod:`~hierstl.campaign.plots`).
Job kinds are in :mod:`~hierstl.campaign.kinds`; a grid is as trusted as code (only hierstl's
kinds run unless imported kinds are allowed).

From the command line::

    python -m hierstl campaign benchmarks/campaigns/smoke.toml --workers 2 --out smoke.parquet

pandas, deltalake and Dask are imported when they are used, not with this package.
"""

from .grid import DEFAULT_MAX_JOBS, DEFAULT_TIMEOUT, Campaign, Job, load_grid, parse_grid
from .kinds import JOB_KINDS, JobKind, job_kind

__all__ = [
    "DEFAULT_MAX_JOBS",
    "DEFAULT_TIMEOUT",
    "JOB_KINDS",
    "Campaign",
    "Job",
    "JobKind",
    "job_kind",
    "load_grid",
    "parse_grid",
]
