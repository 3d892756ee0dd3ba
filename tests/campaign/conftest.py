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
