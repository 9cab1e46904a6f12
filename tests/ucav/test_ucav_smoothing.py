"""Path smoothing, Eqs. (30)–(33): fillet radius, center, tangent points, feasibility."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from metaswarm_ucav.reference import _connection_possible
from metaswarm_ucav.smoothing import connections_possible, fillet_radii, smooth_path, vector_lengths

CORNER = np.array([[0.0, 0, 0], [10, 0, 0], [10, 10, 0]])


def test_right_angle_with_legs_10_and_10_has_radius_5():
    assert fillet_radii(CORNER) == pytest.approx([5.0])
    sm = smooth_path(CORNER, min_turn_radius=5.0, spacing=0.05)
    (f,) = sm.fillets
    assert f.possible and f.beta == pytest.approx(math.pi / 2)
    assert f.center == pytest.approx([5, 5, 0])            # Eq. (33): 5·√2 from w along the bisector
    assert f.entry == pytest.approx([5, 0, 0]) and f.exit == pytest.approx([10, 5, 0])
    arc = sm.points[(sm.points[:, 0] > 5) & (sm.points[:, 1] < 5)]
    assert np.linalg.norm(arc - [5, 5, 0], axis=1) == pytest.approx(np.full(len(arc), 5.0))
    assert sm.length == pytest.approx(5 + 5 + 0.5 * math.pi * 5, rel=1e-3)


def test_radius_uses_the_shorter_leg_and_the_turn():
    W = np.array([[0.0, 0, 0], [6, 0, 0], [6, 20, 0]])
    assert fillet_radii(W) == pytest.approx([3.0])
    # a 60° turn (β = 120°): R = 0.5·10·tan(60°)
    W = np.array([[0.0, 0, 0], [10, 0, 0], [10 + 10 * math.cos(math.pi / 3), 10 * math.sin(math.pi / 3), 0]])
    assert fillet_radii(W) == pytest.approx([5 * math.tan(math.pi / 3)])


def test_straight_and_degenerate_connections_U11():
    straight = np.array([[0.0, 0, 0], [5, 5, 5], [10, 10, 10]])
    assert fillet_radii(straight) == [math.inf]
    d = np.diff(straight, axis=0)
    L = np.linalg.norm(d, axis=1)
    assert connections_possible(d[0], L[0], d[1], L[1], 1e6)
    repeated = np.array([[0.0, 0, 0], [5, 0, 0], [5, 0, 0], [9, 3, 0]])
    d = np.diff(repeated, axis=0)
    L = np.linalg.norm(d, axis=1)
    assert fillet_radii(repeated).tolist() == [0.0, 0.0]
    assert not connections_possible(d[:-1], L[:-1], d[1:], L[1:], 0.0).any()
    back = np.array([[0.0, 0, 0], [5, 0, 0], [1, 0, 0]])
    assert fillet_radii(back) == [0.0]


@pytest.mark.parametrize("radius", [1.0, 1e-100, 1e-200, 5e-324])
def test_a_path_that_turns_back_needs_no_radius_but_zero(radius):
    """Going back along the same line (beta = 0) leaves no room for a fillet: impossible for
    every radius > 0, however small (the squared test underflowed below 1e-154), possible for 0."""
    w = np.array([[0.0, 19.0, 0.0], [0.0, -0.9383823739715282, 12.0], [0.0, 19.0, 0.0]])
    d = np.diff(w, axis=0)
    L = np.linalg.norm(d, axis=1)
    assert fillet_radii(w).tolist() == [0.0]
    assert not connections_possible(d[0], L[0], d[1], L[1], radius)
    assert connections_possible(d[0], L[0], d[1], L[1], 0.0)


def test_the_radius_of_a_near_reversal_keeps_its_digits():
    """A turn by 1e-9 rad short of going back: R = m/2 · tan(beta/2) with beta = 1e-9."""
    beta = 1e-9
    w = np.array([[10.0, 0, 0], [0, 0, 0], [10 * math.cos(beta), 10 * math.sin(beta), 0]])
    assert fillet_radii(w)[0] == pytest.approx(5 * math.tan(beta / 2), rel=1e-6)


@settings(max_examples=200)
@given(pts=st.lists(st.floats(-20, 20, allow_nan=False), min_size=9, max_size=9), r=st.floats(0, 10))
@example(pts=[0.0, 19.0, 0.0, 0.0, -0.9383823739715282, 12.0, 0.0, 19.0, 0.0], r=7.827537007069564e-224)
def test_division_free_test_agrees_with_eq32(pts, r):
    w0, w1, w2 = np.array(pts).reshape(3, 3)
    d1, d2 = w1 - w0, w2 - w1
    L1, L2 = np.linalg.norm(d1), np.linalg.norm(d2)
    if min(L1, L2) < 1e-6:
        return
    R = fillet_radii(np.array([w0, w1, w2]))[0]
    if math.isfinite(R) and abs(R - r) < 1e-7 * max(1, r):
        return                                               # on the boundary: rounding decides
    assert bool(connections_possible(d1, L1, d2, L2, r)) == _connection_possible(w0, w1, w2, r) == (R >= r)


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 8))
def test_smoothed_path_is_tangent_continuous_and_keeps_the_cost_clock(seed, k):
    rng = np.random.default_rng(seed)
    W = np.cumsum(rng.uniform(-10, 10, (k + 2, 3)) + [12, 0, 0], axis=0)
    sm = smooth_path(W, speed=2.0, spacing=0.05)
    assert sm.points[0] == pytest.approx(W[0]) and sm.points[-1] == pytest.approx(W[-1])
    L = np.linalg.norm(np.diff(W, axis=0), axis=1).sum()
    assert sm.length <= L + 1e-9
    assert np.all(np.diff(sm.time) >= -1e-12) and sm.time[-1] == pytest.approx(L / 2.0)
    steps = np.diff(sm.points, axis=0)
    steps = steps[np.linalg.norm(steps, axis=1) > 1e-9]
    u = steps / np.linalg.norm(steps, axis=1)[:, None]
    turn = np.arccos(np.clip(np.einsum("ij,ij->i", u[:-1], u[1:]), -1, 1))
    for f in sm.fillets:
        if f.center is not None:                  # every arc lies in the plane of its segments
            n = np.cross(W[f.index] - W[f.index - 1], W[f.index + 1] - W[f.index])
            assert abs(np.dot(f.center - W[f.index], n)) <= 1e-6 * np.linalg.norm(n) * (1 + f.radius)
            assert np.linalg.norm(f.entry - f.center) == pytest.approx(f.radius)
            assert np.linalg.norm(f.exit - f.center) == pytest.approx(f.radius)
    radii = [f.radius for f in sm.fillets if f.center is not None]
    if radii and min(radii) > 0.5:
        assert turn.max() < 0.2               # no corner left: small steps around every arc


def test_a_straight_path_with_a_segment_whose_square_underflows_has_no_arc():
    """``(0, 0, 2e-162)`` squared underflows: its length, and the unit vector from it, are taken
    scaled (:func:`vector_lengths`), so the connection is straight on, with no arc and no NaN."""
    W = np.array([(0.0, 0.0, 0.0), (0.0, 0.0, 1.975267379678768e-162), (0.0, 0.0, 1.0)])
    assert vector_lengths(np.diff(W, axis=0))[0] == 1.975267379678768e-162
    sm = smooth_path(W, spacing=0.5)
    assert np.isfinite(sm.points).all() and sm.fillets[0].center is None
    assert np.allclose(sm.points[:, :2], 0.0) and sm.length == pytest.approx(1.0)
