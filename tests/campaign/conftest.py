"""A 2-worker Dask LocalCluster shared by the campaign tests (started once per session)."""

import pytest


@pytest.fixture(scope="session")
def dask_client():
    """A client of a LocalCluster with 2 single-threaded, non-daemonic worker processes
    (:func:`hierstl.campaign.run.local_cluster`, as :func:`~hierstl.campaign.run.run_campaign`
    starts it)."""
    from hierstl.campaign.run import local_cluster

    with local_cluster(2) as client:
        yield client


@pytest.fixture
def memory_headroom():
    """Cap this process's address space at its current size plus 2 GiB while the test runs
    (``RLIMIT_AS``): a regression that expands a huge grid fails with MemoryError instead of
    waking the kernel's out-of-memory killer on a shared machine."""
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/status") as status:
        size = next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmSize"))
    cap = size + 2 * 2**30
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield cap
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
