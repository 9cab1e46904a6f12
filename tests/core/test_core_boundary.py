"""Boundary handling (spec A2) as hypothesis properties over random boxes and positions."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import Clip, RandomReinit, Reflect, boundary_operator
from metaswarm.blocks.boundary import clip_kernel, reflect_kernel, reinit_kernel
from metaswarm.core.state import RunContext, SwarmState
from metaswarm.testing.strategies import boxes, swarm_states


@st.composite
def box_and_wild_positions(draw):
    lower, upper = draw(boxes())
    n = draw(st.integers(1, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = draw(st.floats(0.0, 20.0))
    X = lower + (rng.random((n, lower.size)) * (1 + 2 * scale) - scale) * (upper - lower)
    return lower, upper, X


@settings(max_examples=150)
@given(box_and_wild_positions())
def test_every_handler_lands_inside_and_keeps_inside_points(case):
    lower, upper, X = case
    inside = (X >= lower) & (X <= upper)
    u = np.random.default_rng(0).random(X.shape)
    for Y in (clip_kernel(X, lower, upper), reflect_kernel(X, lower, upper), reinit_kernel(X, lower, upper, u)):
        assert Y.shape == X.shape
        assert np.all((Y >= lower) & (Y <= upper))
        assert np.array_equal(Y[inside], X[inside])


@settings(max_examples=100)
@given(box_and_wild_positions())
def test_clip_moves_to_the_nearest_bound_and_reflect_mirrors_once(case):
    lower, upper, X = case
    C = clip_kernel(X, lower, upper)
    assert np.array_equal(C, np.clip(X, lower, upper))
    R = reflect_kernel(X, lower, upper)
    span = upper - lower
    once = (X > upper) & (X <= upper + span)
    expected = np.broadcast_to(2 * upper, X.shape) - X
    np.testing.assert_allclose(R[once], expected[once], rtol=1e-9, atol=1e-9 * np.abs(expected[once]).max(initial=1))


@settings(max_examples=40)
@given(swarm_states())
def test_operators_wrap_the_kernels(case):
    state, ctx = case
    wild = SwarmState(**{**state.fields(), "X": state.X + 2 * ctx.span})
    assert np.array_equal(Clip().step(wild, ctx)["X"], np.broadcast_to(ctx.upper, state.X.shape))
    assert np.all(Reflect().step(wild, ctx)["X"] <= ctx.upper)
    Y = RandomReinit().step(wild, ctx)["X"]
    assert np.all((Y >= ctx.lower) & (Y <= ctx.upper)) and Y.shape == state.X.shape


def test_boundary_operator_by_name_and_error():
    import pytest

    from metaswarm import ConfigError

    assert isinstance(boundary_operator("reflect"), Reflect)
    with pytest.raises(ConfigError, match="boundary = 'wrap' is invalid: choose one of random_reinit, clip, reflect"):
        boundary_operator("wrap")


def test_random_reinit_redraws_uniformly_over_the_whole_box():
    """Every component outside the box is redrawn uniformly over its dimension's whole range.

    20,000 redrawn components per dimension, box bounds that differ per dimension and sign.
    Kolmogorov-Smirnov against U(lower, upper): with a fixed seed the test is deterministic;
    the threshold p > 1e-4 fails a correct implementation once in 10,000 seeds, while a draw
    over a wrong range (half the box, the bounds of another dimension) gives p-values below
    1e-100 at this sample size."""
    from scipy import stats

    lower, upper = np.array([-3.0, 10.0, -400.0]), np.array([5.0, 30.0, -100.0])
    ctx = RunContext(lower, upper, np.random.default_rng(2024))
    side = np.random.default_rng(1).integers(0, 2, (20_000, 3)).astype(bool)
    X = np.where(side, upper + 1.0 + ctx.span, lower - 1.0 - ctx.span)  # every component outside, on both sides
    state = SwarmState(X=X, costs=np.zeros(len(X)), best_x=X[0], best_cost=0.0, iteration=1, evaluations=0)
    Y = RandomReinit().step(state, ctx)["X"]
    for j in range(3):
        p = stats.kstest(Y[:, j], stats.uniform(loc=lower[j], scale=upper[j] - lower[j]).cdf).pvalue
        assert p > 1e-4, f"dimension {j}: redrawn components are not uniform over [{lower[j]}, {upper[j]}] (p = {p:.3g})"
        assert Y[:, j].min() >= lower[j] and Y[:, j].max() <= upper[j]
    # the same, from either side of the box
    assert stats.ks_2samp(Y[side[:, 0], 0], Y[~side[:, 0], 0]).pvalue > 1e-4


def test_random_reinit_leaves_components_inside_the_box():
    lower, upper = np.array([-3.0, 10.0]), np.array([5.0, 30.0])
    ctx = RunContext(lower, upper, np.random.default_rng(0))
    X = np.array([[-3.0, 30.0], [0.0, 40.0], [7.0, 12.5]])
    state = SwarmState(X=X, costs=np.zeros(3), best_x=X[0], best_cost=0.0, iteration=1, evaluations=0)
    Y = RandomReinit().step(state, ctx)["X"]
    inside = (X >= lower) & (X <= upper)
    assert np.array_equal(Y[inside], X[inside]) and not np.any(Y[~inside] == X[~inside])


def test_points_exactly_on_a_bound_are_left_exactly_as_they_are():
    """Inside includes the bounds: no boundary handling moves a point on one, not even by the
    rounding of its own formula (reflection's lb + span is 4e-16 off 1.1 here)."""
    from metaswarm.blocks.boundary import clip_kernel, reflect_kernel, reinit_kernel

    lower, upper = np.array([-0.1, 0.1, -3.3]), np.array([0.7, 0.3, 1.1])
    X = np.stack([lower, upper, (lower + upper) / 2])
    for moved in (clip_kernel(X, lower, upper), reflect_kernel(X, lower, upper),
                  reinit_kernel(X, lower, upper, np.full(X.shape, 0.25))):
        assert np.array_equal(moved, X)
