"""Gridded terrain: heights, exact length under the terrain (against dense sampling), files, scenarios."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.base.errors import ConfigError
from metaswarm_ucav.cost import evaluate_polylines
from metaswarm_ucav.terrain import (BLOCK, ElevationGrid, GridTerrain, bundled_elevation_path, load_grid,
                                 read_heights, segment_under_length)
from metaswarm_ucav.scenario import bundled_scenario, load_scenario, scenario_from_mapping


def dense_under(grid: ElevationGrid, A, B, samples: int = 20001):
    """Length below the terrain by dense sampling: the share of samples with negative clearance."""
    s = np.linspace(0.0, 1.0, samples)
    P = A[:, None] + s[None, :, None] * (B - A)[:, None]
    g = P[..., 2] - grid.height(P[..., 0], P[..., 1])
    return (g < 0).mean(axis=1) * np.linalg.norm(B - A, axis=1), g.min(axis=1)


# ------------------------------------------------------------------------------ heights
def test_bilinear_heights_interpolate_the_nodes_and_are_bilinear_inside_a_cell():
    H = np.array([[0.0, 1.0, 2.0], [3.0, 5.0, 4.0]])
    g = ElevationGrid(H, origin=(10.0, 20.0), cell_size=(2.0, 4.0))
    assert g.height(10.0, 20.0) == 0.0 and g.height(14.0, 24.0) == 4.0
    # the centre of the first cell: the mean of its four corners
    assert g.height(11.0, 22.0) == pytest.approx((0 + 1 + 3 + 5) / 4)
    # outside: the nearest edge point
    assert g.height(-100.0, 20.0) == 0.0 and g.height(100.0, 100.0) == 4.0
    assert (g.x_range, g.y_range) == ((10.0, 14.0), (20.0, 24.0))


def test_nearest_heights_round_half_up_like_their_code():
    H = np.arange(12.0).reshape(3, 4)
    g = ElevationGrid(H, origin=(1.0, 1.0), interpolation="nearest")
    # their H(round(y), round(x)) with 1-based indices
    assert g.height(2.5, 1.2) == H[0, 2]
    assert g.height(2.49, 2.5) == H[2, 1]


def test_bad_grids_are_clear_errors():
    with pytest.raises(ConfigError, match="2 × 2"):
        ElevationGrid(np.zeros((1, 5)))
    with pytest.raises(ConfigError, match="finite"):
        ElevationGrid(np.array([[0.0, np.nan], [1.0, 2.0]]))
    with pytest.raises(ConfigError, match="cell_size"):
        ElevationGrid(np.zeros((2, 2)), cell_size=0.0)


# ------------------------------------------------------------------------------ exact L_under
def test_a_segment_through_a_ridge_cell_has_the_hand_computed_length_under():
    # one cell, heights 0 at x = 0 and 2 at x = 1: h = 2x; the segment z = 1 runs from x = 0 to 1
    g = ElevationGrid(np.array([[0.0, 2.0], [0.0, 2.0]]))
    under = g.under_length(np.array([[0.0, 0.5, 1.0]]), np.array([[1.0, 0.5, 1.0]]))
    assert under[0] == pytest.approx(0.5, abs=1e-12)
    # a saddle h = 4·x·y: z = 1 on the diagonal x = y is under where 4s² > 1, s > 1/2
    g = ElevationGrid(np.array([[0.0, 0.0], [0.0, 4.0]]))
    under = g.under_length(np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 1.0, 1.0]]))
    assert under[0] == pytest.approx(0.5 * math.sqrt(2.0), abs=1e-12)


heights = st.integers(2, 9).flatmap(lambda nx: st.integers(2, 9).map(lambda ny: (ny, nx)))


@settings(max_examples=30, deadline=None)
@given(shape=heights, seed=st.integers(0, 2**32 - 1), interpolation=st.sampled_from(["bilinear", "nearest"]))
def test_grid_under_length_equals_dense_sampling_and_the_verdict_never_disagrees(shape, seed, interpolation):
    rng = np.random.default_rng(seed)
    H = rng.uniform(0.0, 10.0, shape)
    cell = tuple(rng.uniform(0.3, 2.0, 2))
    g = ElevationGrid(H, origin=tuple(rng.uniform(-5, 5, 2)), cell_size=cell, interpolation=interpolation)
    (x0, x1), (y0, y1) = g.x_range, g.y_range
    k = 24
    A = np.column_stack([rng.uniform(x0 - 2, x1 + 2, k), rng.uniform(y0 - 2, y1 + 2, k), rng.uniform(-1, 11, k)])
    B = np.column_stack([rng.uniform(x0 - 2, x1 + 2, k), rng.uniform(y0 - 2, y1 + 2, k), rng.uniform(-1, 11, k)])
    # some segments graze a node from above (the terrain's maximum over a cell is at a node)
    j = rng.integers(0, shape[0], 5)
    i = rng.integers(0, shape[1], 5)
    top = np.column_stack([g.origin[0] + i * cell[0], g.origin[1] + j * cell[1], H[j, i] + 1e-3])
    A[:5], B[:5] = top + [-0.5, -0.3, 0.0], top + [0.5, 0.3, 0.0]
    exact = g.under_length(A, B)
    samples = 8001
    dense, g_min = dense_under(g, A, B, samples)
    L = np.linalg.norm(B - A, axis=1)
    crossings = (np.abs(B[:, 0] - A[:, 0]) / cell[0] + np.abs(B[:, 1] - A[:, 1]) / cell[1]) + 4
    # sampling misses at most one sample spacing per root (two per piece)
    assert np.all(np.abs(exact - dense) <= 2 * crossings * L / (samples - 1) + 1e-9)
    # the verdict: any sample below the terrain means a positive exact length, and vice versa
    # for any dip longer than a few sample spacings
    assert np.all(exact[g_min < 0] > 0)
    assert np.all(dense[exact > 4 * crossings * L / (samples - 1)] > 0)


@pytest.mark.parametrize("low, interpolation", [(0.0, "bilinear"), (40.0, "bilinear"), (40.0, "nearest")])
def test_the_coarse_passes_change_nothing(low, interpolation):
    # low = 40: a plateau with small bumps, so that many pieces lie under a whole block
    rng = np.random.default_rng(3)
    H = low + rng.uniform(0, 50 - low, (3 * BLOCK + 5, 2 * BLOCK + 3))
    g = ElevationGrid(H, interpolation=interpolation)
    k = 200
    top = 60 + 1.5 * low
    A = np.column_stack([rng.uniform(-5, 40, k), rng.uniform(-5, 60, k), rng.uniform(0, top, k)])
    B = np.column_stack([rng.uniform(-5, 40, k), rng.uniform(-5, 60, k), rng.uniform(0, top, k)])
    with_blocks = g.under_length(A, B)
    without = segment_under_length(g.heights, g.origin, g.cell_size, A, B, interpolation, None)
    np.testing.assert_allclose(with_blocks, without, rtol=1e-12, atol=1e-9)
    assert (with_blocks > 0).sum() > 20 and (with_blocks == 0).sum() > 20


def test_vertical_and_far_segments_are_finite_and_nan_rows_stay_nan():
    g = ElevationGrid(np.array([[0.0, 2.0], [0.0, 2.0]]))
    A = np.array([[0.5, 0.5, -1.0], [1e200, 0.5, -1.0], [np.nan, 0.0, 0.0]])
    B = np.array([[0.5, 0.5, 3.0], [-1e200, 0.5, -1.0], [1.0, 1.0, 1.0]])
    under = g.under_length(A, B)
    assert under[0] == pytest.approx(2.0)            # from z = -1 up to the ground at 1
    assert under[1] == pytest.approx(2e200, rel=1e-12)   # below the (clamped) terrain all along
    assert np.isnan(under[2])


# ------------------------------------------------------------------------------ files
@pytest.mark.parametrize("suffix", [".npy", ".npz"])
def test_grids_load_from_numpy_files(tmp_path, suffix):
    H = np.arange(20.0).reshape(4, 5)
    path = tmp_path / f"h{suffix}"
    np.save(path, H) if suffix == ".npy" else np.savez(path, heights=H, other=np.zeros(3))
    g = load_grid(path, origin=(1, 2), cell_size=3.0, vertical_scale=2.0)
    np.testing.assert_array_equal(g.heights, 2 * H)
    assert g.x_range == (1.0, 13.0)


def test_file_errors_name_the_file(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        read_heights(tmp_path / "missing.tif")
    bad = tmp_path / "h.txt"
    bad.write_text("1 2")
    with pytest.raises(ConfigError, match="unknown format"):
        read_heights(bad)
    broken = tmp_path / "h.tif"
    broken.write_bytes(b"not a tiff")
    with pytest.raises(ConfigError, match="cannot be read"):
        read_heights(broken)
    two = tmp_path / "two.npz"
    np.savez(two, a=np.zeros((2, 2)), b=np.zeros((2, 2)))
    with pytest.raises(ConfigError, match="name the heights"):
        read_heights(two)


def test_the_bundled_elevation_model_is_the_spso_terrain_with_its_licence():
    path = bundled_elevation_path()
    assert (path.parent / "LICENSE.txt").read_text().startswith("This program is developed by Manh Duong Phung")
    g = load_grid(path, origin=(1, 1), floor=0.0)
    assert g.shape == (879, 1045)
    assert g.min_height == pytest.approx(48.92, abs=0.01) and g.max_height == pytest.approx(296.04, abs=0.01)


# ------------------------------------------------------------------------------ UCAV scenarios
def _grid_scenario(tmp_path, H, **terrain):
    np.save(tmp_path / "h.npy", H)
    text = "\n".join([
        'name = "g"', "start = [1.0, 1.0, 0.0]", "target = [8.0, 6.0, 0.0]", "lateral_range = 3.0", "waypoints = 2",
        "[terrain]", 'grid = "h.npy"', "x_range = [0.0, 9.0]", "y_range = [0.0, 7.0]",
        *[f"{k} = {v}" for k, v in terrain.items()],
        "[ucav]", "min_turn_radius = 0.0",
    ])
    (tmp_path / "s.toml").write_text(text)
    return load_scenario(tmp_path / "s.toml")


def test_a_scenario_takes_its_grid_relative_to_the_file_and_its_limits_from_it(tmp_path):
    rng = np.random.default_rng(0)
    H = rng.uniform(2.0, 5.0, (8, 10))
    s = _grid_scenario(tmp_path, H, vertical_scale=2.0, altitude_margin=0.5)
    assert isinstance(s.terrain_model, GridTerrain)
    assert s.z_limits == pytest.approx((2 * H.min() - 0.5, 2 * H.max() + 0.5))
    assert s.start_point[2] == pytest.approx(2 * H[1, 1])       # raised to the ground (U2)


def test_the_grid_cost_is_exact_whatever_the_sample_step(tmp_path):
    H = np.zeros((8, 10))
    H[3:5, 4:6] = 10.0                                   # a block in the middle
    s = _grid_scenario(tmp_path, H)
    W = np.array([[1.0, 1.0, 0.0], [4.5, 3.5, 1.0], [6.0, 5.0, 1.0], [8.0, 6.0, 0.0]])
    t = [evaluate_polylines(s, W, step).row(0) for step in (0.5, 0.1, 0.01)]
    assert t[0]["L_under"] > 0 and not t[0]["feasible"]
    assert t[0]["L_under"] == t[1]["L_under"] == t[2]["L_under"]
    exact = GridTerrain(s.terrain_model.grid).under_length(W[:-1], W[1:], 1.0, tolerance=0.0)[0].sum()
    assert t[0]["L_under"] == pytest.approx(exact, rel=1e-9)


def test_a_grid_batch_is_cut_by_paths_only_and_the_cut_changes_no_bit(tmp_path, monkeypatch):
    """The grid terrain does not sample its segments (``samples_segments`` false): a batch of far
    more samples than ``chunk_points`` is one ``under_length`` call, and chunks of a few paths
    give the same terms bit for bit."""
    from metaswarm_ucav.cost import CostModel
    from metaswarm_ucav.terrain import SineTerrain

    assert GridTerrain.samples_segments is False and SineTerrain.samples_segments is True
    H = np.random.default_rng(2).uniform(0.0, 3.0, (8, 10))
    s = _grid_scenario(tmp_path, H)
    rng = np.random.default_rng(3)
    n = 40
    W = np.empty((n, 4, 3))
    W[:, 0], W[:, -1] = s.start_point, s.target_point
    W[:, 1:3, 0] = rng.uniform(1.0, 8.0, (n, 2))
    W[:, 1:3, 1] = rng.uniform(1.0, 6.0, (n, 2))
    W[:, 1:3, 2] = rng.uniform(0.0, 4.0, (n, 2))
    step = 0.001                                         # some 13,000 samples a path at this step
    calls = []
    terrain = s.terrain_model
    measured = terrain.under_length

    def counted(*args, **kwargs):
        calls.append(args[0].shape[0])
        return measured(*args, **kwargs)

    monkeypatch.setattr(terrain, "under_length", counted)
    whole = CostModel(s)
    whole.chunk_points = 1000                            # far below one path's samples: not used
    a = whole.terms(W, step)
    total = whole.total(W, step)
    assert calls == [3 * n, 3 * n] and a.L_under.max() > 0
    assert np.array_equal(total, a.total)
    few = CostModel(s)
    few.chunk_paths = 7
    calls.clear()
    b = few.terms(W, step)
    assert calls == [21] * 5 + [15]
    for key in ("total", "L_under", "L_inside", "L_traj", "feasible"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert np.array_equal(few.total(W, step), total)


def test_a_grid_problem_takes_any_sample_step(tmp_path):
    """The grid is exact: a sample step that would need billions of samples on Eq. (1) is no
    reason to refuse a grid scenario (the Eq. (1) case is refused)."""
    from metaswarm_ucav.problem import UcavProblem

    s = _grid_scenario(tmp_path, np.random.default_rng(5).uniform(0.0, 3.0, (8, 10)))
    X = UcavProblem(s, sample_step=1e-9).lower[None, :] * 0.5
    assert np.array_equal(UcavProblem(s, sample_step=1e-9).total(X), UcavProblem(s, sample_step=0.5).total(X))
    with pytest.raises(ConfigError, match="sample_step = 1e-09 is too small for this scenario"):
        UcavProblem(bundled_scenario("case1"), sample_step=1e-9)


def test_a_path_that_starts_on_the_ground_and_climbs_is_not_under(tmp_path):
    H = np.random.default_rng(1).uniform(0, 1, (8, 10))
    s = _grid_scenario(tmp_path, H)
    W = np.array([s.start_point, [4.0, 3.0, 5.0], [6.0, 5.0, 5.0], s.target_point])
    assert evaluate_polylines(s, W).row(0)["L_under"] == 0.0


def test_a_scenario_fills_no_data_cells_as_its_nodata_says(tmp_path):
    H = np.random.default_rng(4).uniform(1.0, 3.0, (8, 10))
    H[2, 3] = np.nan
    with pytest.raises(ConfigError, match=r"1 of 80 cells are no-data .*nodata = \"lowest\" or nodata = <a height> "
                                          r"\(in the scenario's \[terrain\] table\)"):
        _grid_scenario(tmp_path, H).z_limits
    lowest = _grid_scenario(tmp_path, H, nodata='"lowest"').terrain_model.grid.heights
    assert lowest[2, 3] == np.nanmin(H)
    assert _grid_scenario(tmp_path, H, nodata=0.25).terrain_model.grid.heights[2, 3] == 0.25
    with pytest.raises(ConfigError, match="terrain.nodata = 'zero' is invalid: must be \"refuse\", \"lowest\" or a height"):
        _grid_scenario(tmp_path, H, nodata='"zero"')



def test_a_flat_or_huge_grid_names_its_altitude_limits(tmp_path):
    with pytest.raises(ConfigError, match="Z_min = Z_max = 2: the terrain is flat over the map rectangle and "
                                          "altitude_margin = 0 does not separate them"):
        _grid_scenario(tmp_path, np.full((8, 10), 2.0), altitude_margin=0.0)
    with pytest.raises(ConfigError, match=r"Z_min = 1e\+200 and Z_max = 1e\+200: altitudes beyond ±1e\+100"):
        _grid_scenario(tmp_path, np.full((8, 10), 1e200))


def test_grid_scenario_errors_are_one_line(tmp_path):
    (tmp_path / "s.toml").write_text('[terrain]\ngrid = "nothing.tif"\n')
    with pytest.raises(ConfigError, match="nothing.tif: no such file"):
        load_scenario(tmp_path / "s.toml")
    with pytest.raises(ConfigError, match="cell_size"):
        scenario_from_mapping({"terrain": {"grid": "x.npy", "cell_size": -1}})


def test_the_bundled_spso_terrain_scenario():
    s = bundled_scenario("spso-terrain")
    lo, hi = s.z_limits
    assert lo == pytest.approx(48.92 - 100, abs=0.01) and hi == pytest.approx(296.04 + 100, abs=0.01)
    assert len(s.zones) == 6 and any(z.velocity != (0.0, 0.0) for z in s.zones)


@pytest.mark.parametrize("algorithm", ["pppio", "pio", "pso", "de", "spso"])
def test_every_algorithm_plans_over_the_real_terrain(algorithm):
    from metaswarm import minimize

    r = minimize("ucav-spso-terrain", algorithm, iterations=3, seed=2, population_size=12)
    assert math.isfinite(r.best_cost) and r.evaluations > 0


def test_reports_say_how_a_grid_verdict_is_decided():
    from metaswarm.registry import get_registry
    from metaswarm_ucav.output.report import FEASIBLE_NOTE_GRID, solution_metrics

    p = get_registry().make_problem("ucav-spso-terrain")
    m = solution_metrics(p, 0.5 * (p.lower + p.upper))
    assert m["feasible_note"] == FEASIBLE_NOTE_GRID and m["L_under_error"] == 0.0
    assert m["feasible"] == m["feasible_recheck"]
