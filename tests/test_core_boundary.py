"""Boundary handling (spec A2) as hypothesis properties over random boxes and positions."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import Clip, RandomReinit, Reflect, boundary_operator
from metaswarm.boundary import clip_kernel, reflect_kernel, reinit_kernel
from metaswarm.state import SwarmState
from metaswarm.testing.strategies import boxes, swarm_states


@st.composite
def box_and_wild_positions(draw):
    lower, upper = draw(boxes())
    n = draw(st.integers(1, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = draw(st.floats(0.0, 20.0))
    X = lower + (rng.random((n, lower.size)) * (1 + 2 * scale) - scale) * (upper - lower)
    return lower, upper, X


@settings(max_examples=150, deadline=None)
@given(box_and_wild_positions())
def test_every_handler_lands_inside_and_keeps_inside_points(case):
    lower, upper, X = case
    inside = (X >= lower) & (X <= upper)
    u = np.random.default_rng(0).random(X.shape)
    for Y in (clip_kernel(X, lower, upper), reflect_kernel(X, lower, upper), reinit_kernel(X, lower, upper, u)):
        assert Y.shape == X.shape
        assert np.all((Y >= lower) & (Y <= upper))
        assert np.array_equal(Y[inside], X[inside])


@settings(max_examples=100, deadline=None)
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


@settings(max_examples=40, deadline=None)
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
