"""The one compiled call of an evaluation (:mod:`metaswarm_ucav.call_kernel`,
:meth:`.CostModel._one_call`), on Eq. (1) and on a gridded terrain, gives the bits of the passes
called one by one from Python, and hands back to them every batch they treat otherwise: rows with
a non-finite length, a bad step, on Eq. (1) a path or a segment with too many samples, on a grid
a length whose sum could overflow, a terrain whose totals are not its compiled pass."""

from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.base.errors import ConfigError
from metaswarm.base.io import read_mapping
from metaswarm_ucav.cost import CostModel
from metaswarm_ucav.scenario import bundled_scenario, scenario_from_mapping
from metaswarm_ucav.terrain import ElevationGrid, GridTerrain, SineTerrain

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


def assert_hands_back_what_every_terrain_does(model, W, bad_value):
    """A row with a coordinate ``bad_value`` (its costs NaN, the others' finite), a step that is
    not a positive number (the Python path's error), another dtype or layout (the same costs)."""
    bad = W.copy()
    bad[2, 3, 0] = bad_value
    assert model._one_call(bad, 0.5, True) is None
    total = model.total(bad, 0.5)
    assert np.isnan(total[2]) and np.isfinite(np.delete(total, 2)).all()
    for step in (0.0, -1.0, float("nan"), float("inf")):
        assert model._one_call(W, step, True) is None
        with pytest.raises(ConfigError, match="step"):
            model.total(W, step)
    assert model._one_call(W.astype(np.float32), 0.5, True) is None
    assert model._one_call(np.asfortranarray(W), 0.5, True) is None
    assert np.array_equal(model.total(np.asfortranarray(W), 0.5), model.total(W, 0.5))


def test_batches_the_python_path_treats_otherwise_are_handed_back():
    model = CostModel(CASE1)
    W = random_paths(9, 5, 4)
    assert_hands_back_what_every_terrain_does(model, W, np.nan)
    assert model._one_call(W, 1e-9, True) is None                       # more samples than a path may have
    with pytest.raises(ConfigError, match="samples"):
        model.total(W, 1e-9)
    assert model._one_call(W, "0.5", True) is None                      # not a number: the checks of the Python path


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
    assert terrain.compiled_under_length() is None
    W = random_paths(10, 20, 6)
    assert model._one_call(W, 0.5, True) is None
    assert np.array_equal(model.total(W, 0.5), CostModel(CASE1).total(W, 0.5))


def test_a_sine_terrain_whose_lengths_are_replaced_on_the_instance_keeps_the_python_path():
    terrain = SineTerrain()
    terrain.under_length = lambda *args, **kwargs: SineTerrain.under_length(terrain, *args, **kwargs)
    assert terrain.compiled_under_length() is None
    assert SineTerrain().compiled_under_length()[0] == "coarse"


# ------------------------------------------------------------------------------ gridded terrain
SPSO = bundled_scenario("spso-terrain")


@pytest.fixture(scope="module")
def small_grids(tmp_path_factory):
    """Two small grid scenarios (bilinear and nearest) with zones, on a rough 12 × 15 grid."""
    folder = tmp_path_factory.mktemp("grids")
    np.save(folder / "h.npy", np.random.default_rng(4).uniform(0.0, 3.0, (12, 15)))
    scenarios = {}
    for interpolation in ("bilinear", "nearest"):
        data = {"name": "g", "start": [1.0, 1.0, 0.0], "target": [13.0, 10.0, 0.0], "lateral_range": 4.0,
                "waypoints": 3, "terrain": {"grid": str(folder / "h.npy"), "x_range": [0.0, 14.0],
                                            "y_range": [0.0, 11.0], "interpolation": interpolation},
                "ucav": {"min_turn_radius": 0.0},
                "zones": [{"center": [6.0, 5.0], "radius": 1.5, "velocity": [0.01, 0.0]},
                          {"center": [10.0, 8.0], "radius": 1.0}]}
        scenarios[interpolation] = scenario_from_mapping(data)
    return scenarios


def grid_paths(scenario, seed: int, n: int, waypoints: int) -> np.ndarray:
    """Random polylines from S to T over the scenario's map, many of them through the terrain."""
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1) = scenario.terrain.x_range, scenario.terrain.y_range
    z0, z1 = scenario.z_limits
    W = np.empty((n, waypoints + 2, 3))
    W[:, 0], W[:, -1] = scenario.start_point, scenario.target_point
    W[:, 1:-1, 0] = rng.uniform(x0, x1, (n, waypoints))
    W[:, 1:-1, 1] = rng.uniform(y0, y1, (n, waypoints))
    W[:, 1:-1, 2] = rng.uniform(z0, 0.5 * (z0 + z1), (n, waypoints))
    return W


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40), waypoints=st.integers(0, 8),
       step=st.sampled_from([0.5, 1e-9, 30.0]), with_total=st.booleans(), chunk_paths=st.sampled_from([4096, 3, 1]),
       which=st.sampled_from(["spso", "bilinear", "nearest"]))
def test_the_one_call_on_a_grid_gives_the_bits_of_the_passes_one_by_one(small_grids, seed, n, waypoints, step,
                                                                       with_total, chunk_paths, which):
    scenario = SPSO if which == "spso" else small_grids[which]
    model = CostModel(scenario)
    model.chunk_paths = chunk_paths
    W = grid_paths(scenario, seed, n, waypoints)
    got = model._one_call(W, step, with_total)
    assert got is not None
    assert_same(got, python_path(model, W, step, with_total))
    assert np.array_equal(model.total(W, step), model.terms(W, step).total)


def test_grid_batches_the_python_path_treats_otherwise_are_handed_back():
    model = CostModel(SPSO)
    W = grid_paths(SPSO, 11, 6, 4)
    assert_hands_back_what_every_terrain_does(model, W, np.inf)
    far = W.copy()
    far[1, 2, 0] = 2e299                                  # a length whose sum with the others could overflow
    assert model._one_call(far, 0.5, True) is None
    assert np.array_equal(model.total(far, 0.5), model.terms(far, 0.5).total, equal_nan=True)


class _ReferenceLengths(GridTerrain):
    def under_length(self, starts, ends, step, **kwargs):
        under = self.grid.reference_under_length(starts, ends, kwargs.get("tolerance", 1e-9))
        return under, None


class _OwnGrid(ElevationGrid):
    def under_length(self, A, B, z_shift=0.0):
        return self.reference_under_length(A, B, z_shift)


class _UnknownPass(GridTerrain):
    def compiled_under_length(self):
        return "some other pass", ()


@pytest.mark.parametrize("make", [lambda g: _ReferenceLengths(g), lambda g: GridTerrain(_OwnGrid(g.heights, g.origin, g.cell_size, g.interpolation)),
                                  lambda g: _UnknownPass(g)])
def test_a_grid_terrain_whose_lengths_are_its_own_keeps_the_python_path(make):
    model = CostModel(SPSO)
    grid = SPSO.terrain_model.grid
    model.terrain = make(grid)
    W = grid_paths(SPSO, 12, 25, 10)
    assert model._one_call(W, 0.5, True) is None
    assert np.array_equal(model.total(W, 0.5), CostModel(SPSO).total(W, 0.5))
    assert GridTerrain(grid).compiled_under_length()[0] == "walk"


def test_lengths_replaced_on_the_class_keep_the_python_path(monkeypatch):
    grid = SPSO.terrain_model.grid
    monkeypatch.setattr(ElevationGrid, "under_length", ElevationGrid.reference_under_length)
    assert GridTerrain(grid).compiled_under_length() is None
    own = SineTerrain.under_length
    monkeypatch.setattr(SineTerrain, "under_length", lambda self, *args, **kwargs: own(self, *args, **kwargs))
    assert SineTerrain().compiled_under_length() is None
    model = CostModel(CASE1)
    W = random_paths(13, 20, 6)
    assert model._one_call(W, 0.5, True) is None
    monkeypatch.undo()
    assert model._one_call(W, 0.5, True) is not None
