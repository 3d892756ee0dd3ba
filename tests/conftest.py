"""Shared test configuration: hypothesis profiles.

``ci`` (the default): bounded, no deadlines, derandomized so that a CI run is reproducible (the
same examples every run). ``dev`` (``HYPOTHESIS_PROFILE=dev``): more examples, random seeds, for
exploring; run it before landing changes to a layer.
"""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=200, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
