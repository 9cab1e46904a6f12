"""The shares of crossing pieces from fast clearances of a sure sign (U12; ``docs/ucav.md``,
Performance, *Crossing shares*).

A base piece with one end below the terrain counts the share ``|g0| / (|g0| + |g1|)`` of its
length. :func:`.sine_fast.crossing_end` lets the fast float64 clearance stand in for the exact one
at an end whose sign it decides surely (``|fast| > point_gap + tolerance``): the compiled passes
and the general method (:meth:`.SineTerrain.crossing_clearance`) take the same values, the
verdicts are those of the exact clearances, and each such share is within
``max(gap0, gap1) / (|g0| + |g1|)`` of the exact-value share, which the error bound of ``L_under``
adds."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from metaswarm_ucav.terrain import SineTerrain, sine_fast
from metaswarm_ucav.terrain.interface import Terrain
from metaswarm_ucav.terrain.sine_kernel import _clearance

TOL = 1e-9


class ExactSharesSineTerrain(SineTerrain):
    """Eq. (1) with every crossing share from exact clearances (the default of :class:`Terrain`)."""

    crossing_clearance = Terrain.crossing_clearance


@njit(cache=False)
def _scalar(x, y, z, a, b):
    """The scalar fast clearance and its ``point_gap`` at each point."""
    fast, gap = np.empty(x.shape[0]), np.empty(x.shape[0])
    for i in range(x.shape[0]):
        fast[i] = sine_fast.fast_clearance(x[i], y[i], z[i], a, b)
        gap[i] = sine_fast.point_gap(x[i], y[i], z[i], a, b)
    return fast, gap


@njit(cache=False)
def _ends(fast, x, y, z, a, b, tolerance, excluded):
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = sine_fast.crossing_end(fast[i], x[i], y[i], z[i], a, b, tolerance, excluded)
    return out


def _points(seed, n=4000, reach=120.0):
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(-reach, reach, (2, n))
    z = SineTerrain().height(x, y) + rng.normal(0.0, 1e-3, n) * rng.choice([1e-6, 1e-3, 1.0], n)
    return x, y, z


def test_the_vectorised_fast_clearances_are_the_scalar_ones_bit_for_bit():
    """No fused products in the vectorised loop: each value is the scalar function's at the point,
    which is what lets the general method reproduce the compiled shares."""
    x, y, z = _points(1)
    vector = np.empty(x.size)
    sine_fast.fast_clearances(x, y, z, 0.2, 0.1, vector)
    assert np.array_equal(vector.view(np.int64), _scalar(x, y, z, 0.2, 0.1)[0].view(np.int64))


def test_the_point_gap_bounds_the_distance_from_the_exact_clearance():
    x, y, z = _points(2)
    fast, gap = _scalar(x, y, z, 0.2, 0.1)
    exact = np.array([_clearance(*p, 0.2, 0.1, 0.0) for p in zip(x.tolist(), y.tolist(), z.tolist())])
    assert np.all(np.abs(fast - exact) <= 0.5 * gap)
    assert gap.max() < 1e-9
    assert math.isinf(sine_fast.point_gap(1e9, 0.0, 0.0, 0.2, 0.1))
    assert math.isinf(sine_fast.point_gap(math.nan, 0.0, 0.0, 0.2, 0.1))


def test_a_crossing_end_takes_its_fast_value_only_where_the_sign_is_sure():
    x, y, z = _points(3)
    fast, gap = _scalar(x, y, z, 0.2, 0.1)
    margin = gap + TOL
    free, excluded = _ends(fast, x, y, z, 0.2, 0.1, TOL, False), _ends(fast, x, y, z, 0.2, 0.1, TOL, True)
    sure = np.abs(fast) > margin
    assert sure.any() and (~sure).any()
    assert np.array_equal(free[sure], fast[sure]) and np.isnan(free[~sure]).all()
    above, below = fast > margin, fast < -margin
    assert np.array_equal(excluded[above], fast[above]) and np.all(excluded[below] == 0.0)
    assert np.isnan(excluded[~sure]).all()


def _grazing_segments(seed, k=300):
    """Segments crossing the surface of Eq. (1) at shallow angles, some ends excluded."""
    rng = np.random.default_rng(seed)
    terrain = SineTerrain()
    sx, sy = rng.uniform(-80, 80, (2, k))
    angle, length = rng.uniform(0, 2 * math.pi, k), rng.uniform(1.0, 25.0, k)
    ex, ey = sx + length * np.cos(angle), sy + length * np.sin(angle)
    starts = np.column_stack([sx, sy, terrain.height(sx, sy) + rng.uniform(-0.5, 0.5, k)])
    ends = np.column_stack([ex, ey, terrain.height(ex, ey) + rng.uniform(-0.5, 0.5, k)])
    return starts, ends, rng.random(k) < 0.2, rng.random(k) < 0.2


@pytest.mark.parametrize("seed", [0, 1])
def test_fast_shares_move_lengths_within_their_bound_and_keep_every_verdict(seed):
    starts, ends, ex0, ex1 = _grazing_segments(seed)
    kw = dict(exclude_start=ex0, exclude_end=ex1, tolerance=TOL)
    fast_under, fast_err = SineTerrain().under_length(starts, ends, 0.5, **kw)
    exact_under, exact_err = ExactSharesSineTerrain().under_length(starts, ends, 0.5, **kw)
    total, _ = SineTerrain().under_length(starts, ends, 0.5, with_error=False, **kw)
    assert np.array_equal(total, fast_under)                       # totals() are terms() bit for bit
    assert np.array_equal(fast_under > 0, exact_under > 0)          # the same verdicts
    moved = np.abs(fast_under - exact_under)
    assert np.all(moved <= fast_err - exact_err + 1e-15 * np.maximum(1.0, exact_under))
    assert np.all(fast_err >= exact_err)
    changed = fast_under != exact_under
    assert changed.sum() > 10 and moved.max() < 1e-8              # last bits only, of many segments
    # the shares' part of the bound is what it says: piece · max gap / (|g0| + |g1|), far below a sample
    assert (fast_err - exact_err).max() < 1e-7


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), step=st.sampled_from([0.05, 0.5, 2.0]),
       depth=st.floats(1e-9, 1.0))
def test_fast_shares_agree_with_exact_shares_within_the_bound(seed, step, depth):
    rng = np.random.default_rng(seed)
    terrain = SineTerrain()
    k = 20
    sx, sy, ex, ey = rng.uniform(-60, 60, (4, k))
    starts = np.column_stack([sx, sy, terrain.height(sx, sy) + rng.uniform(-depth, depth, k)])
    ends = np.column_stack([ex, ey, terrain.height(ex, ey) + rng.uniform(-depth, depth, k)])
    fast_under, fast_err = terrain.under_length(starts, ends, step, tolerance=TOL)
    exact_under, exact_err = ExactSharesSineTerrain().under_length(starts, ends, step, tolerance=TOL)
    assert np.array_equal(terrain.under_length(starts, ends, step, tolerance=TOL, with_error=False)[0], fast_under)
    assert np.array_equal(fast_under > 0, exact_under > 0)
    assert np.all(np.abs(fast_under - exact_under) <= fast_err - exact_err + 1e-15 * np.maximum(1.0, exact_under))


def test_segments_beyond_the_fast_sines_arguments_keep_their_exact_shares():
    """Far from the origin the fast sine does not apply (``point_gap = inf``): the shares are those
    of the exact clearances, in the compiled pass and in the general method."""
    starts, ends, _, _ = _grazing_segments(5, k=40)
    starts[:, :2] += 1e9
    ends[:, :2] += 1e9
    terrain = SineTerrain()
    starts[:, 2] = terrain.height(starts[:, 0], starts[:, 1]) - 0.2
    ends[:, 2] = terrain.height(ends[:, 0], ends[:, 1]) + 0.2
    fast_under, fast_err = terrain.under_length(starts, ends, 0.5, tolerance=TOL)
    exact_under, exact_err = ExactSharesSineTerrain().under_length(starts, ends, 0.5, tolerance=TOL)
    assert (exact_under > 0).all()
    assert np.array_equal(fast_under, exact_under) and np.array_equal(fast_err, exact_err)
    assert np.array_equal(terrain.under_length(starts, ends, 0.5, tolerance=TOL, with_error=False)[0], fast_under)


@njit(cache=False)
def _fused(x, y, z):
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = sine_fast.fused_multiply_add(x[i], y[i], z[i])
    return out


def test_the_fused_multiply_add_rounds_once():
    """``x·y + z`` rounded once, as the exact rational value rounds: where the product's rounding
    matters (``z = −fl(x·y)``, the product's own rounding error), and on random operands."""
    from fractions import Fraction

    rng = np.random.default_rng(4)
    x, y = rng.uniform(-4, 4, (2, 2000))
    z = np.concatenate([-(x[:1000] * y[:1000]), rng.uniform(-4, 4, 1000)])
    got = _fused(x, y, z)
    exact = [float(Fraction(a) * Fraction(b) + Fraction(c)) for a, b, c in zip(x.tolist(), y.tolist(), z.tolist())]
    assert np.array_equal(got, exact)
    assert np.count_nonzero(got[:1000]) > 900                     # unfused, x·y − fl(x·y) would be 0
