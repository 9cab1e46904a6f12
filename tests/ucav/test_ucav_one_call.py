"""The one compiled call of an evaluation on Eq. (1) (:mod:`metaswarm_ucav.call_kernel`,
:meth:`.CostModel._one_call`) gives the bits of the passes called one by one from Python, and hands
back to them every batch they treat otherwise: rows with a non-finite length, a bad step, a path
or a segment with too many samples, a terrain whose totals are not the coarse pass."""

from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.base.errors import ConfigError
from metaswarm.base.io import read_mapping
from metaswarm_ucav.cost import CostModel
from metaswarm_ucav.scenario import bundled_scenario, scenario_from_mapping
from metaswarm_ucav.terrain import SineTerrain

from test_ucav_sample_blocks import random_paths

CASE1 = bundled_scenario("case1")


def python_path(model, W, step, with_total):
    """:meth:`CostModel._constrained` with the one call switched off."""
    model._one_call = lambda *args: None
    try:
        return model._constrained(W, step, with_total)
    finally:
        del model._one_call


def assert_same(got, expected):
    for a, b in zip(got, expected):
        if b is None:
            assert a is None
        else:
            assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 60), waypoints=st.integers(0, 12),
       step=st.sampled_from([0.5, 0.1, 0.03, 2]), with_total=st.booleans(),
       chunks=st.sampled_from([(1 << 18, 4096), (300, 3), (1, 1)]))
def test_the_one_call_gives_the_bits_of_the_passes_one_by_one(seed, n, waypoints, step, with_total, chunks):
    model = CostModel(CASE1)
    model.chunk_points, model.chunk_paths = chunks
    W = random_paths(seed, n, waypoints)
    got = model._one_call(W, step, with_total)
    assert got is not None
    assert_same(got, python_path(model, W, step, with_total))
    assert_same(model._constrained(W, step, with_total), got)


@pytest.mark.parametrize("case", ["case1", "case2", "case3"])
def test_the_bundled_cases_take_the_one_call_with_the_same_costs(case):
    model = CostModel(bundled_scenario(case))
    W = random_paths(7, 150, 10)
    assert model._one_call(W, 0.5, True) is not None
    assert np.array_equal(model.total(W, 0.5), model.terms(W, 0.5).total)
    assert_same(model._constrained(W, 0.5, True), python_path(model, W, 0.5, True))


def test_a_scenario_without_zones_gets_no_danger_term():
    with resources.as_file(resources.files("metaswarm_ucav") / "scenarios" / "case1.toml") as path:
        data = read_mapping(path)
    data.pop("zones", None)
    model = CostModel(scenario_from_mapping(data))
    assert model.zone_count == 0
    W = random_paths(8, 30, 6)
    got = model._one_call(W, 0.5, True)
    assert got is not None
    assert_same(got, python_path(model, W, 0.5, True))


def test_batches_the_python_path_treats_otherwise_are_handed_back():
    model = CostModel(CASE1)
    W = random_paths(9, 5, 4)
    bad = W.copy()
    bad[2, 3, 0] = np.nan
    assert model._one_call(bad, 0.5, True) is None
    total = model.total(bad, 0.5)
    assert np.isnan(total[2]) and np.isfinite(np.delete(total, 2)).all()
    for step in (0.0, -1.0, float("nan"), float("inf")):
        assert model._one_call(W, step, True) is None
        with pytest.raises(ConfigError, match="step"):
            model.total(W, step)
    assert model._one_call(W, 1e-9, True) is None                       # more samples than a path may have
    with pytest.raises(ConfigError, match="samples"):
        model.total(W, 1e-9)
    assert model._one_call(W, "0.5", True) is None                      # not a number: the checks of the Python path
    assert model._one_call(W.astype(np.float32), 0.5, True) is None
    assert model._one_call(np.asfortranarray(W), 0.5, True) is None
    assert np.array_equal(model.total(np.asfortranarray(W), 0.5), model.total(W, 0.5))


class _OwnSampling(SineTerrain):
    def sample_clearance(self, starts, steps, counts):
        return super().sample_clearance(starts, steps, counts)


class _OwnLengths(SineTerrain):
    def under_length(self, *args, **kwargs):
        return super().under_length(*args, **kwargs)


@pytest.mark.parametrize("terrain", [_OwnSampling(), _OwnLengths()])
def test_a_terrain_whose_totals_are_not_the_coarse_pass_keeps_the_python_path(terrain):
    model = CostModel(CASE1)
    model.terrain = terrain
    assert terrain.coarse_settings() is None
    W = random_paths(10, 20, 6)
    assert model._one_call(W, 0.5, True) is None
    assert np.array_equal(model.total(W, 0.5), CostModel(CASE1).total(W, 0.5))
