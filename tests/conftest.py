"""Shared fixtures and the one Hypothesis profile of the suite (see tests/README.md)."""

import os

import pytest
from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")

#: One profile for every property test: no per-example deadline (the shared CI machine is noisy
#: and numba compiles on first use). Tests set only their number of examples.
settings.register_profile("metaswarm", deadline=None)
settings.load_profile("metaswarm")


@pytest.fixture(scope="session")
def registry():
    from metaswarm.registry import get_registry

    return get_registry()
