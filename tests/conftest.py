import os

# Tests run single-threaded pools so two test processes (or CI next to a helper) don't thrash.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("LP_NUM_THREADS", "1")

import pytest  # noqa: E402


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "sim" in item.keywords:
            item.add_marker(pytest.mark.timeout(900))
