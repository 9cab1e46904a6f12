import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def registry():
    from metaswarm.registry.manager import get_registry

    return get_registry()
