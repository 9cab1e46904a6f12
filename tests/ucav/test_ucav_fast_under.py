"""The totals-only path of the cost (``CostModel.total``, with the compiled single pass of
``SineTerrain.under_length``) against the general method (``CostModel.terms``): the same
floating-point totals and lengths below the terrain, on random populations and on paths built to
graze a crest between two samples, at every sample step."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm_ucav.cost import RECHECK_SAMPLE_STEP, cost_model
from metaswarm_ucav.scenario import bundled_scenario
from metaswarm_ucav.terrain import Terrain

from test_ucav_certified import crest_path

CASE1 = bundled_scenario("case1")
MODEL = cost_model(CASE1)
STEPS = (0.5, 0.1, RECHECK_SAMPLE_STEP)


def general_under(W, step):
    """Per path, ``L_under`` from the general numpy method of the terrain interface."""
    m = W.shape[1] - 1
    start = np.zeros((W.shape[0], m), dtype=bool)
    start[:, 0] = True
    end = np.zeros_like(start)
    end[:, -1] = True
    under, _ = Terrain.under_length(MODEL.terrain, W[:, :-1].reshape(-1, 3), W[:, 1:].reshape(-1, 3), step,
                                    exclude_start=start.ravel(), exclude_end=end.ravel(),
                                    tolerance=MODEL.tolerance, with_error=False)
    return under.reshape(W.shape[0], m).sum(axis=1)


def fast_under(W, step):
    return MODEL._under(W, step, False)[0]


@settings(max_examples=15)
@given(seed=st.integers(0, 2**32 - 1), waypoints=st.integers(0, 8), low=st.booleans())
def test_random_populations_get_the_same_totals_and_lengths(seed, waypoints, low):
    rng = np.random.default_rng(seed)
    n = 12
    W = np.empty((n, waypoints + 2, 3))
    W[:, 0], W[:, -1] = CASE1.start_point, CASE1.target_point
    W[:, 1:-1, :2] = rng.uniform(-5, 110, (n, waypoints, 2))
    W[:, 1:-1, 2] = rng.uniform(-3.0, 1.5 if low else 6.0, (n, waypoints))   # many paths cross the terrain
    for step in (0.5, 0.1):
        assert np.array_equal(MODEL.total(W, step), MODEL.terms(W, step).total)
        assert np.array_equal(fast_under(W, step), general_under(W, step))


crest_legs = st.tuples(st.floats(5, 95), st.floats(5, 105), st.floats(0, 2 * math.pi), st.floats(4, 25))


@settings(max_examples=15)
@given(spec=crest_legs, depth=st.floats(1e-7, 0.05), sign=st.sampled_from([-1.0, 1.0]))
def test_paths_grazing_a_crest_get_the_same_totals_and_lengths(spec, depth, sign):
    x, y, angle, length = spec
    A = np.array([x, y])
    B = A + length * np.array([math.cos(angle), math.sin(angle)])
    W, _, _ = crest_path(CASE1, A, B, sign * depth)
    W = W[None]
    for step in STEPS:
        assert np.array_equal(MODEL.total(W, step), MODEL.terms(W, step).total)
        assert np.array_equal(fast_under(W, step), general_under(W, step))
    if sign > 0:                                   # above the crest: certified clear, after refinement
        assert fast_under(W, 0.5)[0] == 0
    elif depth > 1e-6:                             # below it by more than the tolerance: found
        assert fast_under(W, 0.5)[0] > 0
