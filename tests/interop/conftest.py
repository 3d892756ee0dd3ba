"""The ``slow`` marker of the stlpy scenario tests: heavier backends/scenarios run only with
``HIERSTL_SLOW=1`` (every scenario still runs once, quickly, without it)."""

import os

import pytest


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: heavier stlpy scenario runs (HIERSTL_SLOW=1)")


def pytest_collection_modifyitems(config, items):
    if os.environ.get("HIERSTL_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow scenario run; set HIERSTL_SLOW=1")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
