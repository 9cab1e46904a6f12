"""The polynomial sine and the fast clearance of :mod:`.sine_fast`, against libm and the exact
clearance of :func:`.sine_kernel._clearance`: within the bounds the coarse-to-fine ``L_under``
decides with (``SIN_ERROR``, ``float64_error_bound``), on dense grids around the reduction's
boundaries, over the whole argument range, and on hypothesis-drawn points, boxes and terrains."""

import math
from decimal import Decimal, localcontext

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from metaswarm_ucav.terrain import sine_fast
from metaswarm_ucav.terrain.sine_kernel import _clearance

UNIT = 2.0**-53


@njit(cache=False)
def _sines(v):
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[i] = sine_fast.fast_sin(v[i])
    return out


def libm_sin(v):
    return np.array([math.sin(x) for x in v.tolist()])


def test_two_pi_is_split_into_a_short_head_and_a_tail():
    """``k·P1`` is exact for ``|k| < 2²²`` (at most 31 significant bits) and ``P1 + P2`` is ``2π``
    far below what the reduction needs."""
    head, tail = sine_fast.TWO_PI_HIGH, sine_fast.TWO_PI_LOW
    mantissa, _ = math.frexp(head)
    assert math.ldexp(mantissa, 31) == int(math.ldexp(mantissa, 31))
    with localcontext() as context:
        context.prec = 80
        residual = abs(Decimal(sine_fast._TWO_PI_DIGITS) - Decimal(head) - Decimal(tail))
        for k in (float(2**22 - 1), 2654435.0, 12345.0):
            assert Decimal(k) * Decimal(head) == Decimal(k * head)   # the product is exact
    assert residual < Decimal("1e-24")
    assert 0 < abs(tail) < 2.0**-28


def test_the_sine_is_within_its_bound_around_every_boundary_of_the_reduction():
    """Arguments next to odd multiples of π (where ``round(v/2π)`` changes and ``|r|`` is largest),
    to multiples of 2π and to 0, for multiples up to the argument limit."""
    k = np.unique(np.concatenate([np.arange(-200, 201), np.geomspace(1, 2**24 / (2 * math.pi), 300).round(),
                                  -np.geomspace(1, 2**24 / (2 * math.pi), 300).round()]))
    centres = np.concatenate([(2 * k + 1) * math.pi, 2 * k * math.pi])
    offsets = np.concatenate([np.linspace(-1e-6, 1e-6, 41), [-0.5, -0.1, 0.1, 0.5]])
    v = (centres[:, None] + offsets[None, :]).ravel()
    v = np.concatenate([v, np.nextafter(centres, np.inf), np.nextafter(centres, -np.inf)])
    v = v[np.abs(v) <= sine_fast.ARGUMENT_LIMIT]
    error = np.abs(_sines(v) - libm_sin(v))
    assert error.max() <= sine_fast.SIN_ERROR, error.max()
    assert error.max() > 1e-13                                  # (the grid reaches the polynomial's corners)


@settings(max_examples=300)
@given(v=st.floats(-sine_fast.ARGUMENT_LIMIT, sine_fast.ARGUMENT_LIMIT, allow_nan=False))
def test_the_sine_is_within_its_bound_anywhere_in_its_range(v):
    assert abs(_sines(np.array([v]))[0] - math.sin(v)) <= sine_fast.SIN_ERROR


def test_the_sine_on_a_million_arguments_of_every_magnitude():
    rng = np.random.default_rng(3)
    v = np.concatenate([rng.uniform(-10, 10, 300_000), rng.uniform(-1e4, 1e4, 300_000),
                        rng.choice([-1, 1], 400_000) * np.exp(rng.uniform(-30, math.log(2**24), 400_000))])
    assert np.abs(_sines(v) - np.sin(v)).max() <= sine_fast.SIN_ERROR


boxes = st.tuples(st.sampled_from([1.0, 10.0, 150.0, 1e3, 1e5, 1e6, 1e7]), st.sampled_from([1.0, 10.0, 1e3, 1e5]))
terrains = st.tuples(st.floats(-2.0, 2.0), st.floats(0.0, 2.0))


@settings(max_examples=200)
@given(box=boxes, terrain=terrains, seed=st.integers(0, 2**32 - 1))
def test_the_fast_clearance_is_within_the_bound_of_its_box(box, terrain, seed):
    """Points drawn in a box ``|x|, |y| <= reach``, ``|z| <= height``: the fast clearance is within
    half the returned bound (its first part) of the exact one, where the bound says it applies;
    and the bound is small enough to decide with (below 1e-9 on the bundled cases' map)."""
    (reach, top), (a, b) = box, terrain
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(-reach, reach, (2, 2000))
    z = rng.uniform(-top, top, 2000)
    bound, ok = sine_fast.float64_error_bound(reach, reach, top, a, b)
    r = math.hypot(reach, reach)
    expected_ok = max(0.2 * reach + 1, 0.2 * reach, abs(a) * r + 2, abs(b) * r) <= sine_fast.ARGUMENT_LIMIT
    assert ok == expected_ok and bound > 0
    if not ok:
        return
    fast = np.empty(2000)
    sine_fast.fast_clearances(x, y, z, a, b, fast)
    exact = np.array([_clearance(*p, a, b, 0.0) for p in zip(x.tolist(), y.tolist(), z.tolist())])
    assert np.abs(fast - exact).max() <= 0.5 * bound
    if reach <= 150 and top <= 10 and abs(a) <= 0.5 and b <= 0.5:
        assert bound < 1e-9


def test_arguments_beyond_the_limit_or_nan_are_refused():
    assert sine_fast.float64_error_bound(1e8, 0.0, 1.0, 0.2, 0.1)[1] is False
    assert sine_fast.float64_error_bound(100.0, 100.0, 1.0, 1e6, 0.1)[1] is False
    assert sine_fast.float64_error_bound(math.nan, 1.0, 1.0, 0.2, 0.1)[1] is False
    assert sine_fast.float64_error_bound(100.0, 100.0, 10.0, 0.2, 0.1)[1] is True
