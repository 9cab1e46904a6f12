"""The compiled exact ``L_under`` of the gridded terrain (:mod:`metaswarm_ucav.terrain.grid_walk`) gives
the lengths of the vectorised formulation (:func:`~metaswarm_ucav.terrain.segment_under_length`) bit
for bit: on generated segments over small random grids (any block levels, both interpolations) and
over the SPSO elevation model (above, below, crossing, along cell edges, through nodes, vertical,
zero-length, outside the grid), and on UCAV populations of ``ucav-spso-terrain``, down to the cost
and its verdicts; and that the roots it leaves unsolved (``surely_not_negative``) are those whose
share below is exactly 0.0."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm_ucav.terrain import ElevationGrid, GridTerrain, block_bounds
from metaswarm_ucav.terrain.grid_kernel import _coarse, segment_under_length, walk_bounds
from metaswarm_ucav.terrain.grid_quadratic import negative_measure, share_below, surely_not_negative
from metaswarm_ucav.terrain.grid_walk import _clear_of_blocks, _in_blocks, under_lengths


def walk(grid: ElevationGrid, A, B, levels, z_shift: float = 0.0) -> np.ndarray:
    """The compiled walk with the block levels ``levels`` (any, coarsest first)."""
    H = grid.heights
    nearest = grid.interpolation == "nearest"
    return under_lengths(np.ascontiguousarray(A, dtype=float), np.ascontiguousarray(B, dtype=float), z_shift,
                         H, nearest, grid.max_height, *grid.origin, *grid.cell_size,
                         *walk_bounds(block_bounds(grid.heights, levels)))


def reference(grid: ElevationGrid, A, B, levels) -> np.ndarray:
    return segment_under_length(grid.heights, grid.origin, grid.cell_size, np.asarray(A, dtype=float),
                                np.asarray(B, dtype=float), grid.interpolation, block_bounds(grid.heights, levels))


# ------------------------------------------------------------------------------ segment strategies
def segments(grid: ElevationGrid, count: int):
    """``count`` segments over ``grid`` (map coordinates), each of one kind: anywhere (ends up to
    three cells outside the grid), along a grid line, from node to node, vertical, zero-length, with
    coordinates on half-way lines; altitudes about the terrain's range, exactly at a node's height,
    or far above or below."""
    (x0, x1), (y0, y1) = grid.x_range, grid.y_range
    cx, cy = grid.cell_size
    ny, nx = grid.shape
    lo, hi = grid.min_height, grid.max_height
    span = hi - lo + 1.0
    coordinate_x = st.one_of(st.floats(x0 - 3 * cx, x1 + 3 * cx),
                             st.integers(-2, nx + 1).map(lambda i: x0 + i * cx),
                             st.integers(-1, nx).map(lambda i: x0 + (i + 0.5) * cx))
    coordinate_y = st.one_of(st.floats(y0 - 3 * cy, y1 + 3 * cy),
                             st.integers(-2, ny + 1).map(lambda j: y0 + j * cy),
                             st.integers(-1, ny).map(lambda j: y0 + (j + 0.5) * cy))
    node = st.tuples(st.integers(0, nx - 1), st.integers(0, ny - 1))
    altitude = st.one_of(st.floats(lo - 0.5 * span, hi + 0.5 * span), st.sampled_from([lo, hi, lo - 1e3, hi + 1e3]),
                         node.map(lambda ij: float(grid.heights[ij[1], ij[0]])))
    point = st.tuples(coordinate_x, coordinate_y, altitude)

    @st.composite
    def one(draw):
        kind = draw(st.sampled_from(["any", "along x line", "along y line", "node to node", "vertical", "zero length"]))
        a = list(draw(point))
        b = list(draw(point))
        if kind == "along x line":
            b[1] = a[1] = y0 + draw(st.integers(0, ny - 1)) * cy
        elif kind == "along y line":
            b[0] = a[0] = x0 + draw(st.integers(0, nx - 1)) * cx
        elif kind == "node to node":
            (i, j), (k, m) = draw(node), draw(node)
            a[:2] = [x0 + i * cx, y0 + j * cy]
            b[:2] = [x0 + k * cx, y0 + m * cy]
        elif kind == "vertical":
            b[:2] = a[:2]
        elif kind == "zero length":
            b = list(a)
        return a, b

    return st.lists(one(), min_size=1, max_size=count).map(
        lambda pairs: (np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])))


@st.composite
def small_grids(draw):
    ny, nx = draw(st.integers(2, 40)), draw(st.integers(2, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    flavour = draw(st.sampled_from(["smooth", "rough", "terraces"]))
    H = rng.normal(0.0, 10.0, (ny, nx))
    if flavour == "smooth":
        H = np.cumsum(np.cumsum(H, axis=0), axis=1) / 10.0
    elif flavour == "terraces":                    # equal heights: flat cells and ties with the altitude
        H = np.round(H / 5.0) * 5.0
    origin = draw(st.sampled_from([(0.0, 0.0), (1.0, 1.0), (-12.5, 3.25)]))
    cell = draw(st.sampled_from([1.0, (2.0, 0.5), (0.3, 0.7)]))
    return ElevationGrid(H, origin=origin, cell_size=cell, interpolation=draw(st.sampled_from(["bilinear", "nearest"])))


LEVEL_SETS = [(), (4,), (16, 4), (3, 2), (8, 4, 2)]


# ------------------------------------------------------------------------------ small random grids
@settings(max_examples=150)
@given(data=st.data(), grid=small_grids(), levels=st.sampled_from(LEVEL_SETS))
def test_the_walk_gives_the_vectorised_lengths_bit_for_bit_on_small_grids(data, grid, levels):
    A, B = data.draw(segments(grid, 40))
    expected = reference(grid, A, B, levels)
    np.testing.assert_array_equal(walk(grid, A, B, levels), expected)
    if levels == (16, 4):                          # the grid's own entry, which takes the default levels
        np.testing.assert_array_equal(grid.under_length(A, B), expected)


@settings(max_examples=40)
@given(data=st.data(), grid=small_grids(), shift=st.sampled_from([0.0, 1e-9, 0.25]))
def test_the_altitude_shift_is_the_one_of_the_vectorised_entry(data, grid, shift):
    A, B = data.draw(segments(grid, 20))
    np.testing.assert_array_equal(grid.under_length(A, B, shift), grid.reference_under_length(A, B, shift))


def test_non_finite_segments_get_nan_and_leave_the_others_unchanged():
    grid = ElevationGrid(np.array([[0.0, 2.0, 1.0], [1.0, 3.0, 0.0], [2.0, 0.0, 1.0]]))
    A = np.array([[0.0, 0.0, 1.0], [np.nan, 0.0, 1.0], [0.1, 0.2, 0.5], [0.0, np.inf, 1.0]])
    B = np.array([[2.0, 2.0, 1.0], [1.0, 1.0, 1.0], [1.9, 1.7, 1.5], [1.0, 1.0, 1.0]])
    out = grid.under_length(A, B)
    assert np.isnan(out[[1, 3]]).all() and np.isfinite(out[[0, 2]]).all() and out[0] > 0
    np.testing.assert_array_equal(out, grid.reference_under_length(A, B))
    np.testing.assert_array_equal(out[[0, 2]], grid.under_length(A[[0, 2]], B[[0, 2]]))


def test_no_segments_and_misshapen_segments():
    grid = ElevationGrid(np.zeros((3, 3)))
    assert grid.under_length(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0,)
    with pytest.raises(ValueError, match=r"\(k, 3\)"):
        grid.under_length(np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"\(k, 3\)"):
        grid.under_length(np.zeros((2, 2)), np.zeros((2, 2)))


# ------------------------------------------------------------------------------ the SPSO grid
@pytest.fixture(scope="module")
def spso_problem(registry):
    return registry.make_problem("ucav-spso-terrain")


@pytest.fixture(scope="module")
def spso_grid(spso_problem) -> ElevationGrid:
    return spso_problem.cost.terrain.grid


@settings(max_examples=60)
@given(data=st.data())
def test_the_walk_gives_the_vectorised_lengths_bit_for_bit_on_the_spso_grid(spso_grid, data):
    A, B = data.draw(segments(spso_grid, 60))
    out = spso_grid.under_length(A, B)
    np.testing.assert_array_equal(out, spso_grid.reference_under_length(A, B))


@settings(max_examples=30)
@given(seed=st.integers(0, 2**32 - 1), reach=st.sampled_from([3.0, 30.0, 300.0]))
def test_segments_close_to_the_spso_terrain_get_the_vectorised_lengths(spso_grid, seed, reach):
    # ends a few metres above or below the surface: most segments cross it, many several times
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1) = spso_grid.x_range, spso_grid.y_range
    A = np.column_stack([rng.uniform(x0, x1, 200), rng.uniform(y0, y1, 200), np.zeros(200)])
    B = A + np.column_stack([rng.normal(0.0, reach, (200, 2)), np.zeros(200)])
    for P in (A, B):
        P[:, 2] = spso_grid.height(P[:, 0], P[:, 1]) + rng.normal(0.0, 5.0, 200)
    out = spso_grid.under_length(A, B)
    np.testing.assert_array_equal(out, spso_grid.reference_under_length(A, B))
    assert (out > 0).any() and (out == 0).any()


# ------------------------------------------------------------------------------ UCAV populations
def ucav_populations(problem, seed: int, size: int = 150):
    """A random population, one of paths 1 % apart around one random path, and one pressed down onto
    the floor of the altitude bounds (most of its paths under the terrain somewhere)."""
    rng = np.random.default_rng(seed)
    lo, hi = problem.lower, problem.upper
    centre = lo + rng.random(problem.dimension) * (hi - lo)
    random = lo + rng.random((size, problem.dimension)) * (hi - lo)
    close = np.clip(centre + rng.normal(0.0, 0.01, (size, problem.dimension)) * (hi - lo), lo, hi)
    low = lo + rng.random((size, problem.dimension)) ** 4 * (hi - lo)
    return {"random": random, "close": close, "low": low}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ucav_populations_get_the_vectorised_lengths_and_the_same_costs_and_verdicts(spso_problem, seed, monkeypatch):
    terrain = spso_problem.cost.terrain
    assert isinstance(terrain, GridTerrain)
    tolerance = spso_problem.cost.tolerance
    populations = ucav_populations(spso_problem, seed)
    walked = {kind: spso_problem.evaluate(X) for kind, X in populations.items()}
    under = {}
    for kind, X in populations.items():
        W = spso_problem.polylines(X)
        A, B = W[:, :-1].reshape(-1, 3), W[:, 1:].reshape(-1, 3)
        under[kind] = terrain.under_length(A, B, 0.5, tolerance=tolerance)[0]
        np.testing.assert_array_equal(under[kind], terrain.grid.reference_under_length(A, B, tolerance))
    both = np.concatenate(list(under.values()))
    assert (both > 0).sum() > 100 and (both == 0).sum() > 100

    monkeypatch.setattr(type(terrain.grid), "under_length", type(terrain.grid).reference_under_length)
    for kind, X in populations.items():
        vectorised = spso_problem.evaluate(X)
        np.testing.assert_array_equal(walked[kind].costs, vectorised.costs)
        np.testing.assert_array_equal(walked[kind].ineq, vectorised.ineq)


def test_a_segment_handing_on_more_sub_segments_than_the_first_buffers_hold(spso_grid):
    # along the surface over 600 cells: hundreds of 4 × 4 blocks to hand on to the cells
    x0, y0 = spso_grid.x_range[0], spso_grid.y_range[0]
    t = np.linspace(0.0, 1.0, 7)
    x = x0 + 200.0 + 600.0 * t
    y = y0 + 150.0 + 500.0 * t
    W = np.column_stack([x, y, spso_grid.height(x, y) + np.array([0.5, -0.5, 0.25, -0.25, 1.0, -1.0, 0.0])])
    A, B = W[:-1], W[1:]
    A = np.vstack([A, [[x[0], y[0], spso_grid.height(x[0], y[0]) - 0.2]]])
    B = np.vstack([B, [[x[-1], y[-1], spso_grid.height(x[-1], y[-1]) + 0.2]]])
    for levels in [(16, 4), (4,), (2,)]:
        np.testing.assert_array_equal(walk(spso_grid, A, B, levels), reference(spso_grid, A, B, levels))


@pytest.mark.parametrize("size, levels", [(3, ()), (5, (2,))])
def test_crossings_whose_keys_tie_at_a_high_rank_with_the_later_one_first(size, levels):
    """Past rank 2¹⁸ the merge key ``index + s/2`` no longer tells apart two crossings 10⁻¹³ apart:
    the ``u`` crossing, a hair after the ``v`` crossing, is taken first, so the parameter steps
    back. The piece after it starts where no piece ended (the walk must not take over the previous
    end's coordinates), and the lengths are still the vectorised formulation's: at a node of the
    cells (no block level) and at a corner of the blocks (one level of 2-cell blocks)."""
    rng = np.random.default_rng(5)
    H = np.random.default_rng(size).uniform(0.0, 5.0, (size, size))
    grid = ElevationGrid(H, origin=(0.0, 0.0), cell_size=1.0)
    n = 2**18 + 2000
    shift = rng.uniform(1e-14, 3e-13, n)              # the u crossing a hair after the v crossing
    c = (size - 1) / 2                                # both lines through the middle node
    A = np.column_stack([c - 0.8 * c - shift, np.full(n, c - 0.7 * c), rng.uniform(0.5, 4.5, n)])
    B = np.column_stack([np.full(n, c + 0.8 * c), np.full(n, c + 0.7 * c), rng.uniform(0.5, 4.5, n)])
    expected = reference(grid, A, B, levels)
    assert ((expected > 0) & (expected < np.linalg.norm(B - A, axis=1))).sum() > n // 4   # partly under
    np.testing.assert_array_equal(walk(grid, A, B, levels), expected)


@given(x=st.one_of(st.floats(allow_nan=False), st.floats(-1e-300, 1e-300), st.sampled_from([-0.0, 5e-324, -5e-324])),
       b=st.one_of(st.integers(1, 2**20), st.integers(0, 20).map(lambda k: 2**k)))
def test_block_coordinates_by_the_reciprocal_are_the_quotient_bit_for_bit(x, b):
    """:func:`_in_blocks` multiplies by ``1/b`` for a power of two ``b`` (subnormal and infinite
    ``x`` included) and divides otherwise: the same number as ``x / b`` either way."""
    got = _in_blocks(x, b, 1.0 / b)
    assert np.float64(got).tobytes() == np.float64(x / b).tobytes()


def test_the_walk_reads_each_block_bounds_where_walk_bounds_puts_them(spso_grid):
    sizes, bounds, shapes = walk_bounds(spso_grid._blocks)
    assert list(sizes) == [b for b, _, _ in spso_grid._blocks]
    for (b, top, bottom), (first, rows, cols) in zip(spso_grid._blocks, shapes):
        assert (rows, cols) == top.shape
        pairs = bounds[2 * first:2 * (first + rows * cols)].reshape(rows, cols, 2)
        np.testing.assert_array_equal(pairs[..., 0], bottom)
        np.testing.assert_array_equal(pairs[..., 1], top)
    assert shapes[-1, 0] + shapes[-1, 1] * shapes[-1, 2] == bounds.size // 2
    no_levels = walk_bounds(())
    assert no_levels[0].size == 0 and no_levels[1].shape == (2,) and no_levels[2].shape == (0, 3)


# ------------------------------------------------------------------------------ roots that cannot matter
def coefficients():
    """Coefficients ``(c2, c1, c0)`` of clearance quadratics: any, with a double root, with roots at or
    just beside 0 and 1, with a tiny quadratic term, of mixed magnitudes, subnormal, infinite, NaN."""
    value = st.one_of(st.floats(-1e6, 1e6), st.floats(-1e-6, 1e-6), st.sampled_from([0.0, -0.0, 1.0, -1.0]),
                      st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e-310, 1e-310))
    near = st.one_of(st.floats(-1e-9, 1e-9), st.sampled_from([0.0, 1e-16, -1e-16, 2.0**-52, -(2.0**-52)]))

    @st.composite
    def roots(draw):                       # c2 (s − r1)(s − r2), roots at 0, 1 or ½ give or take a hair
        a = draw(st.floats(-1e3, 1e3).filter(lambda a: a != 0.0))
        r1 = draw(st.sampled_from([0.0, 1.0, 0.5])) + draw(near)
        r2 = draw(st.one_of(st.just(r1), st.sampled_from([0.0, 1.0, 0.5]).map(lambda r: r + 1e-12), st.floats(-3.0, 4.0)))
        return a, -a * (r1 + r2), a * r1 * r2

    @st.composite
    def lines(draw):                       # nearly linear: c2 tiny against c1 and c0
        c1 = draw(st.floats(-100.0, 100.0))
        c0 = draw(st.floats(-100.0, 100.0))
        return draw(st.floats(-1e-12, 1e-12)), c1, c0 + draw(near)

    @st.composite
    def margins(draw):                     # lowest value over [0, 1] about the certificate's margin
        c2 = draw(st.floats(-10.0, 10.0))
        c1 = draw(st.floats(-10.0, 10.0))
        lowest = min(0.0, c1 + c2, -c1 * c1 / (4 * c2) if c2 > 0 and 0 < -c1 / (2 * c2) < 1 else 0.0)
        scale = abs(c2) + abs(c1) + 1.0
        return c2, c1, -lowest + draw(st.sampled_from([-1.0, 0.0, 1.0, 1e-3])) * scale * 1e-12

    return st.one_of(st.tuples(value, value, value), roots(), lines(), margins())


@settings(max_examples=3000)
@given(c=coefficients())
def test_a_share_certified_clear_is_the_zero_the_roots_give(c):
    c2, c1, c0 = c
    exact = negative_measure(c2, c1, c0)
    if surely_not_negative(c2, c1, c0):
        assert exact == 0.0 and math.copysign(1.0, exact) == 1.0
    assert np.float64(share_below(c2, c1, c0)).tobytes() == np.float64(exact).tobytes()


def test_the_certificate_decides_clear_quadratics_and_leaves_the_others():
    assert surely_not_negative(0.0, 0.0, 1.0) and surely_not_negative(1.0, -1.0, 0.3)    # lowest 0.05 at ½
    assert not surely_not_negative(1.0, -1.0, 0.25)                                        # touches 0 at ½
    assert not surely_not_negative(0.0, -1.0, 0.5) and not surely_not_negative(0.0, 1.0, 0.0)
    assert not surely_not_negative(math.nan, 0.0, 1.0) and not surely_not_negative(0.0, 0.0, math.inf)
    assert not surely_not_negative(0.0, 0.0, 1e-310)                                       # below the absolute margin


@settings(max_examples=200)
@given(seed=st.integers(0, 2**32 - 1))
def test_cell_pieces_certified_clear_have_no_share_below(seed):
    # the coefficients of real cell pieces, as the walk forms them, a few metres about the surface
    rng = np.random.default_rng(seed)
    h00, h10, h01, h11 = rng.normal(0.0, 5.0, 4)
    ua, va = rng.random(2)
    ub, vb = np.clip([ua, va] + rng.normal(0.0, 0.3, 2), 0.0, 1.0)
    za, zb = rng.normal(0.0, 5.0, 2)
    ex, ey, kk = h10 - h00, h01 - h00, h00 - h10 - h01 + h11
    qx, qy = ub - ua, vb - va
    c2 = -kk * qx * qy
    c1 = (zb - za) - (ex * qx + ey * qy + kk * (ua * qy + va * qx))
    c0 = za - (h00 + ex * ua + ey * va + kk * ua * va)
    exact = negative_measure(c2, c1, c0)
    assert not surely_not_negative(c2, c1, c0) or exact == 0.0
    assert share_below(c2, c1, c0) == exact


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), lift=st.sampled_from([0.0, 1e-12, 1e-6, 1.0]), reach=st.sampled_from([20.0, 200.0]))
def test_a_segment_the_box_test_passes_over_is_clear_at_every_piece(spso_grid, seed, lift, reach):
    """:func:`_clear_of_blocks` passes over a segment only if the coarsest level would find every
    piece of it clear (the vectorised level, :func:`.grid_kernel._coarse`: nothing under, nothing
    handed on); ends at the highest node of the box, raised by ``lift`` or by up to 2 m."""
    rng = np.random.default_rng(seed)
    b, top, _ = spso_grid._blocks[0]
    _, bounds, shapes = walk_bounds(spso_grid._blocks)
    (x0, x1), (y0, y1) = spso_grid.x_range, spso_grid.y_range
    n = 300
    A = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), np.zeros(n)])
    B = A + np.column_stack([rng.normal(0.0, reach, (n, 2)), np.zeros(n)])
    (ox, oy), (cx, cy) = spso_grid.origin, spso_grid.cell_size
    u0, v0, u1, v1 = (A[:, 0] - ox) / cx, (A[:, 1] - oy) / cy, (B[:, 0] - ox) / cx, (B[:, 1] - oy) / cy
    rows, cols = top.shape
    for k in range(n):
        i0, i1 = (np.clip(np.floor(np.array(sorted([u0[k], u1[k]])) / b), 0, cols - 1)).astype(int)
        j0, j1 = (np.clip(np.floor(np.array(sorted([v0[k], v1[k]])) / b), 0, rows - 1)).astype(int)
        highest = top[j0:j1 + 1, i0:i1 + 1].max()
        A[k, 2], B[k, 2] = highest + lift + rng.choice([0.0, 2.0]) * rng.random(2)
    passed = np.array([_clear_of_blocks(bounds, *shapes[0], u0[k] / b, v0[k] / b, u1[k] / b, v1[k] / b, A[k, 2], B[k, 2])
                       for k in range(n)])
    assert passed.any() and (lift > 0 or not passed.all())
    k = np.flatnonzero(passed)
    out = np.zeros(k.size)
    handed = _coarse(spso_grid._blocks[0], np.arange(k.size), u0[k], v0[k], A[k, 2], u1[k], v1[k], B[k, 2],
                     np.ones(k.size), out)
    assert handed[0].size == 0 and not out.any()
    np.testing.assert_array_equal(spso_grid.under_length(A, B), spso_grid.reference_under_length(A, B))


@pytest.mark.parametrize("far", [-1e13, -1e9, 1e13])
def test_a_segment_from_far_off_the_grid_gets_the_vectorised_lengths(spso_grid, far):
    """One end far beyond the grid, the other on it, just above the terrain: the box test must
    allow for the rounding of the walk's block coordinates there (errors of order ``|u0|·2⁻⁵²``)."""
    rng = np.random.default_rng(11)
    (x0, x1), (y0, y1) = spso_grid.x_range, spso_grid.y_range
    n = 400
    B = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), np.zeros(n)])
    A = B.copy()
    A[:, 0] = far
    A[:, 1] = B[:, 1] + rng.normal(0.0, 1e-3, n) * abs(far) * rng.integers(0, 2, n)
    top = spso_grid.max_height
    B[:, 2] = spso_grid.height(B[:, 0], B[:, 1]) + rng.uniform(0.0, 2.0, n)
    A[:, 2] = B[:, 2] + rng.uniform(0.0, 1.0, n) * (top - B[:, 2])
    np.testing.assert_array_equal(spso_grid.under_length(A, B), spso_grid.reference_under_length(A, B))
