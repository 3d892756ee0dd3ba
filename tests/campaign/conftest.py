"""A 2-worker Dask LocalCluster shared by the campaign tests (started once per session)."""

import dask
import pytest


@pytest.fixture(scope="session")
def dask_client():
    """A client of a LocalCluster with 2 single-threaded, non-daemonic worker processes (as
    :func:`hierstl.campaign.run.run_campaign` starts it)."""
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.worker.daemon": False}):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()
