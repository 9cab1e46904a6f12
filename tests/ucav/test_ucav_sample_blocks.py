"""The terrain of Eq. (1) samples a batch in blocks of whole segments (``SAMPLE_BLOCK`` samples, and
``COARSE_BLOCK`` coarse samples in the coarse-to-fine pass), so that the time per sample does not
grow with the batch (issue 23): the blocks cover every segment once, in
order, and change no bit of the clearances, of their error bound, of ``L_under`` or of the cost."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import metaswarm_ucav.terrain.sine as sine
from metaswarm_ucav.cost import cost_model
from metaswarm_ucav.scenario import bundled_scenario
from metaswarm_ucav.terrain.sine import SineTerrain, sample_blocks
from metaswarm_ucav.terrain.sine_kernel import segment_pieces

CASE1 = bundled_scenario("case1")


@settings(max_examples=60)
@given(counts=st.lists(st.integers(1, 400), min_size=0, max_size=60), block=st.integers(1, 2000))
def test_blocks_cover_every_segment_once_in_order_and_hold_about_a_block(counts, block):
    counts = np.array(counts, dtype=np.int64)
    blocks = sample_blocks(counts, block)
    assert blocks[0][0] == 0 and blocks[-1][1] == counts.size
    assert all(lo < hi or counts.size == 0 for lo, hi in blocks)
    assert all(a[1] == b[0] for a, b in zip(blocks, blocks[1:]))
    for lo, hi in blocks:
        samples = int((counts[lo:hi] + 1).sum())
        assert samples <= block or hi - lo == 1      # only a segment alone may hold more
        if hi < counts.size:                         # as many segments as fit
            assert samples + counts[hi] + 1 > block


def random_paths(seed: int, n: int, waypoints: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    W = np.empty((n, waypoints + 2, 3))
    W[:, 0], W[:, -1] = CASE1.start_point, CASE1.target_point
    W[:, 1:-1, :2] = rng.uniform(-5, 110, (n, waypoints, 2))
    W[:, 1:-1, 2] = rng.uniform(-3.0, 4.0, (n, waypoints))          # many paths cross the terrain
    return W


@pytest.fixture
def one_block(monkeypatch):
    """Run the body once with tiny blocks and once with a single block (of samples, and of the coarse
    pass's coarse samples); return both results."""
    def both(compute):
        monkeypatch.setattr(sine, "SAMPLE_BLOCK", 1 << 40)
        monkeypatch.setattr(sine, "COARSE_BLOCK", 1 << 40)
        whole = compute()
        monkeypatch.setattr(sine, "SAMPLE_BLOCK", 97)
        monkeypatch.setattr(sine, "COARSE_BLOCK", 29)
        return whole, compute()
    return both


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), waypoints=st.integers(0, 12))
def test_blocks_change_no_clearance_and_no_bound(seed, waypoints):
    W = random_paths(seed, 8, waypoints)
    starts, ends = W[:, :-1].reshape(-1, 3), W[:, 1:].reshape(-1, 3)
    D = ends - starts
    steps, counts, _ = segment_pieces(D, np.sqrt((D * D).sum(axis=1)), 0.5)
    terrain = SineTerrain()
    old = sine.SAMPLE_BLOCK
    try:
        sine.SAMPLE_BLOCK = 1 << 40
        whole, whole_error = terrain.sample_clearance(starts, steps, counts)
        sine.SAMPLE_BLOCK = 97
        blocked, blocked_error = terrain.sample_clearance(starts, steps, counts)
    finally:
        sine.SAMPLE_BLOCK = old
    assert len(sample_blocks(counts, 97)) > 1 or counts.sum() < 97
    assert blocked.dtype == whole.dtype and np.array_equal(blocked, whole) and blocked_error == whole_error


@pytest.mark.parametrize("waypoints", [0, 3, 10, 40])
def test_blocks_change_no_length_below_the_terrain_and_no_cost(one_block, waypoints):
    model = cost_model(CASE1)
    W = random_paths(waypoints, 20, waypoints)
    for step in (0.5, 0.1):
        (under, total, terms), (under_b, total_b, terms_b) = one_block(
            lambda: (model._under(W, step, False)[0], model.total(W, step), model.terms(W, step)))
        assert np.array_equal(under, under_b) and np.array_equal(total, total_b)
        for key, value in terms.row(0).items():
            assert np.array_equal(getattr(terms, key), getattr(terms_b, key)), key
        assert (under > 0).any()                     # the batch does exercise the refinement
