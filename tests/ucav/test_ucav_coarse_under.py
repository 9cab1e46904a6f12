"""The coarse-to-fine ``L_under`` of the terrain of Eq. (1) (``SineTerrain.under_length`` without
the error bound, ``sine.COARSE_STRIDE > 1``, :func:`.sine_coarse.under_lengths`) against the plain
pass over every piece (stride 1): the same lengths and the same costs bit for bit, on segments
built near, above, below and across the terrain, grazing it at the tolerance, long and short,
through the cone point ``r = 0``, far beyond the fast sine's arguments, with excluded ends, at
every batch size and block size, and on random and converged UCAV populations; and the coarse
decisions themselves (intervals certified clear or below) checked against exact clearances."""

import math
from contextlib import contextmanager
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import metaswarm as ms
import metaswarm_ucav.terrain.sine as sine
from metaswarm_ucav.cost import cost_model
from metaswarm_ucav.scenario import bundled_scenario
from metaswarm_ucav.terrain import Terrain
from metaswarm_ucav.terrain import sine_coarse as coarse_kernel
from metaswarm_ucav.terrain import sine_fast
from metaswarm_ucav.terrain import sine_kernel as kernel
from metaswarm_ucav.terrain.sine import SineTerrain, fast_error_bound, height, height_f32

from test_ucav_certified import crest_path

CASE1 = bundled_scenario("case1")
MODEL = cost_model(CASE1)
TERRAIN = SineTerrain()
TOL = 1e-9
STRIDES = (2, 3, 4, 8, 16)


@contextmanager
def stride(k: int):
    """The compiled ``under_length`` with coarse stride ``k`` (1: the plain pass)."""
    with mock.patch.object(sine, "COARSE_STRIDE", k):
        yield


def under(starts, ends, step, exclude_start, exclude_end, k):
    with stride(k):
        out, error = TERRAIN.under_length(starts, ends, step, exclude_start=exclude_start, exclude_end=exclude_end,
                                          tolerance=TOL, with_error=False)
    assert error is None
    return out


# an end's height relative to the terrain: far, near, at the tolerance, on it
offsets = st.one_of(
    st.floats(-4.0, 4.0),
    st.floats(-1e-3, 1e-3),
    st.sampled_from([0.0, TOL, -TOL, 0.5 * TOL, -0.5 * TOL, 2 * TOL, -2 * TOL, 1e-6, -1e-6]),
)
lengths = st.one_of(st.floats(1e-3, 1.0), st.floats(1.0, 20.0), st.floats(20.0, 150.0))
origins = st.one_of(st.tuples(st.floats(-5, 110), st.floats(-5, 110)),
                    st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)))     # near the cone point


@st.composite
def segments(draw):
    """Segments from ``(x, y)`` along an angle, each end ``offset`` above the terrain (below if
    negative); some through the cone point ``r = 0`` exactly, some vertical."""
    count = draw(st.integers(1, 12))
    starts, ends = np.empty((count, 3)), np.empty((count, 3))
    for j in range(count):
        x, y = draw(origins)
        angle, length = draw(st.floats(0, 2 * math.pi)), draw(lengths)
        kind = draw(st.sampled_from(["any", "any", "cone", "vertical"]))
        if kind == "cone":                              # the horizontal line passes through the origin
            x, y = -0.5 * length * math.cos(angle), -0.5 * length * math.sin(angle)
        ex, ey = (x, y) if kind == "vertical" else (x + length * math.cos(angle), y + length * math.sin(angle))
        z0 = float(height(x, y)) + draw(offsets)
        z1 = (z0 + draw(st.floats(-3, 3))) if kind == "vertical" else float(height(ex, ey)) + draw(offsets)
        starts[j], ends[j] = (x, y, z0), (ex, ey, z1)
    exclude_start = np.array(draw(st.lists(st.booleans(), min_size=count, max_size=count)))
    exclude_end = np.array(draw(st.lists(st.booleans(), min_size=count, max_size=count)))
    return starts, ends, exclude_start, exclude_end


@settings(max_examples=150)
@given(batch=segments(), step=st.sampled_from([0.5, 0.1, 0.37, 2.0]), k=st.sampled_from(STRIDES))
def test_coarse_to_fine_gives_the_plain_pass_bits_on_any_segments(batch, step, k):
    starts, ends, exclude_start, exclude_end = batch
    plain = under(starts, ends, step, exclude_start, exclude_end, 1)
    coarse = under(starts, ends, step, exclude_start, exclude_end, k)
    assert np.array_equal(coarse, plain), (coarse, plain)
    general, _ = Terrain.under_length(TERRAIN, starts, ends, step, exclude_start=exclude_start,
                                      exclude_end=exclude_end, tolerance=TOL, with_error=False)
    assert np.array_equal(coarse, general)


def ucav_populations(n: int = 150, seed: int = 3):
    """A random population of ``ucav-case1`` (uniform in the bounds) and a converged one (1 % normal
    offsets around the best path of a short PSO run), as polylines."""
    problem = ms.get_registry().make_problem("ucav-case1")
    rng = np.random.default_rng(seed)
    lo, hi = problem.lower, problem.upper
    good = ms.minimize(problem, "pso", iterations=40, seed=seed, population_size=30).best_x
    random = lo + rng.random((n, problem.dimension)) * (hi - lo)
    converged = np.clip(good + rng.normal(0.0, 0.01, (n, problem.dimension)) * (hi - lo), lo, hi)
    return problem, {"random": problem.polylines(random), "converged": problem.polylines(converged)}


@pytest.fixture(scope="module")
def populations():
    return ucav_populations()


@pytest.mark.parametrize("kind", ["random", "converged"])
@pytest.mark.parametrize("k", [4, 8, 16])
def test_ucav_populations_get_the_same_costs_and_lengths_bit_for_bit(populations, kind, k):
    problem, pops = populations
    W = pops[kind]
    for step in (problem.sample_step, 0.1):
        with stride(1):
            plain_total, plain_under = MODEL.total(W, step), MODEL._under(W, step, False)[0]
        with stride(k):
            coarse_total, coarse_under = MODEL.total(W, step), MODEL._under(W, step, False)[0]
        assert np.array_equal(coarse_total, plain_total)
        assert np.array_equal(coarse_under, plain_under)
        assert np.array_equal(coarse_total, MODEL.terms(W, step).total)   # the general method's terms
    assert (plain_under > 0).any()
    if kind == "converged":                                             # both verdicts occur
        assert (plain_under == 0).any()


@pytest.mark.parametrize("kind", ["random", "converged"])
def test_the_default_settings_give_the_plain_bits_at_every_batch_size(populations, kind):
    """The shipped stride on batches of 1 … 150 paths, in one block of segments and in blocks of a
    few coarse samples (and the plain pass in small sample blocks): the plain pass's bits."""
    problem, pops = populations
    W = pops[kind]
    for n in (1, 2, 7, 20, 150):
        with stride(1):
            plain = MODEL.total(W[:n], problem.sample_step)
            with mock.patch.object(sine, "SAMPLE_BLOCK", 97):
                assert np.array_equal(MODEL.total(W[:n], problem.sample_step), plain)
        assert np.array_equal(MODEL.total(W[:n], problem.sample_step), plain)
        for block in (1, 5, 97):
            with mock.patch.object(sine, "COARSE_BLOCK", block):
                assert np.array_equal(MODEL.total(W[:n], problem.sample_step), plain)


crest_legs = st.tuples(st.floats(5, 95), st.floats(5, 105), st.floats(0, 2 * math.pi), st.floats(4, 25))


@settings(max_examples=25)
@given(spec=crest_legs, depth=st.sampled_from([1e-10, 5e-10, 1e-9, 2e-9, 1e-8, 1e-6, 1e-3]),
       sign=st.sampled_from([-1.0, 1.0]), k=st.sampled_from(STRIDES))
def test_paths_grazing_a_crest_at_the_tolerance_get_the_same_bits(spec, depth, sign, k):
    x, y, angle, length = spec
    A = np.array([x, y])
    B = A + length * np.array([math.cos(angle), math.sin(angle)])
    W = crest_path(CASE1, A, B, sign * depth)[0][None]
    for step in (0.5, 0.1):
        with stride(1):
            plain = MODEL.total(W, step), MODEL._under(W, step, False)[0]
        with stride(k):
            coarse = MODEL.total(W, step), MODEL._under(W, step, False)[0]
        assert np.array_equal(coarse[0], plain[0]) and np.array_equal(coarse[1], plain[1])


def test_an_excluded_end_is_never_inside_an_interval_decided_below():
    """A segment deep below the terrain: with its start (or end) excluded, the piece at that end is
    a crossing piece, not one with both ends below; the coarse pass must leave it to the fine one."""
    starts = np.array([[30.0, 40.0, float(height(30.0, 40.0)) - 3.0]] * 4)
    ends = np.array([[45.0, 52.0, float(height(45.0, 52.0)) - 3.0]] * 4)
    exclude_start = np.array([False, True, False, True])
    exclude_end = np.array([False, False, True, True])
    plain = under(starts, ends, 0.5, exclude_start, exclude_end, 1)
    for k in STRIDES:
        assert np.array_equal(under(starts, ends, 0.5, exclude_start, exclude_end, k), plain)
    L = float(np.linalg.norm(ends[0] - starts[0]))
    assert plain == pytest.approx(L, rel=1e-12)                   # all of it below (an excluded end counts 0)
    _, counts, below, _, _, _ = decide(starts, ends, 0.5, 8, exclude_start, exclude_end)
    assert below[0] == counts[0]
    n = int(counts[0])
    last = n - 8 * ((n - 1) // 8)                                   # pieces of the last interval
    assert (below[1], below[2], below[3]) == (n - 8, n - last, n - 8 - last)


def decide(starts, ends, step, k, exclude_start=None, exclude_end=None):
    """The coarse pass on one batch, in one block: ``(steps, counts, below, runs, fine x, y)``."""
    D = ends - starts
    steps, counts, _ = kernel.segment_pieces(D, np.sqrt((D * D).sum(axis=1)), step)
    errors, _, all_fast = coarse_kernel.segment_errors(starts, steps, counts, TERRAIN.a, TERRAIN.b)
    assert all_fast
    n_coarse = (counts + k - 1) // k + 1
    total = int(n_coarse.sum())
    x, y, z = coarse_kernel.coarse_points(starts, steps, counts, n_coarse, k, 0, counts.size, total)
    coarse = np.empty(total)
    sine_fast.fast_clearances(x, y, z, TERRAIN.a, TERRAIN.b, coarse)
    no = np.zeros(counts.size, dtype=bool)
    below = np.zeros(counts.size, dtype=np.int64)
    runs, n_points = coarse_kernel.decide_intervals(
        starts, steps, counts, D, coarse, errors, no if exclude_start is None else exclude_start,
        no if exclude_end is None else exclude_end, TOL, TERRAIN.curvature_bound, TERRAIN.a, TERRAIN.b, k, 0,
        counts.size, below)
    fx, fy, _ = coarse_kernel.run_points(starts, steps, runs, n_points)
    return steps, counts, below, runs, fx, fy


def sample_points(starts, steps, counts):
    """Every sample ``start + i·step`` of every segment, as the compiled passes form them (float64)."""
    i = np.concatenate([np.arange(n + 1) for n in counts]).astype(float)
    j = np.repeat(np.arange(counts.size), counts + 1)
    return [starts[j, c] + i * steps[j, c] for c in range(3)]


@pytest.mark.parametrize("kind", ["random", "converged"])
def test_coarse_decisions_hold_on_the_exact_clearance_and_the_runs_are_the_fine_samples(populations, kind):
    """Every sample of an interval decided below is more than the tolerance below the terrain, every
    sample of one decided clear is above it (exact double-precision clearances at all fine samples);
    the runs are the undecided intervals, in order, and their samples are those the plain pass
    evaluates; and the coarse pass decides most pieces (it saves work on both populations)."""
    _, pops = populations
    W = pops[kind]
    starts, ends = np.ascontiguousarray(W[:, :-1].reshape(-1, 3)), np.ascontiguousarray(W[:, 1:].reshape(-1, 3))
    k = 8
    steps, counts, below, runs, fx, fy = decide(starts, ends, 0.5, k)
    px, py, _ = sample_points(starts, steps, counts)
    first = np.concatenate([[0], np.cumsum(counts + 1)])
    by_segment = {}
    for j, lo, hi, offset in runs.tolist():
        by_segment.setdefault(j, []).append((lo, hi, offset))
    undecided_pieces = 0
    for j in range(counts.size):
        n = int(counts[j])
        i = np.arange(n + 1)
        g = (starts[j, 2] + i * steps[j, 2]) - height(starts[j, 0] + i * steps[j, 0], starts[j, 1] + i * steps[j, 1])
        in_run = np.zeros(n, dtype=bool)
        previous_hi = -1
        for lo, hi, offset in by_segment.get(j, []):
            assert lo % k == 0 and (hi % k == 0 or hi == n) and lo < hi and lo > previous_hi
            previous_hi = hi
            in_run[lo:hi] = True
            assert np.array_equal(fx[offset:offset + hi - lo + 1], px[first[j] + lo:first[j] + hi + 1])
            assert np.array_equal(fy[offset:offset + hi - lo + 1], py[first[j] + lo:first[j] + hi + 1])
        undecided_pieces += int(in_run.sum())
        decided = ~in_run
        # a decided piece has both ends decided the same way: surely below or surely clear
        ends_below = (g[:-1] < -TOL) & (g[1:] < -TOL)
        ends_clear = (g[:-1] > TOL) & (g[1:] > TOL)
        assert np.all(ends_below[decided] | ends_clear[decided])
        assert int(below[j]) == int((decided & ends_below).sum())
    share = undecided_pieces / int(counts.sum())
    assert share < 0.5, share
    if kind == "random":
        assert below.sum() > 0.2 * counts.sum()


@pytest.mark.parametrize("kind", ["random", "converged"])
def test_the_shipped_stride_evaluates_about_a_third_of_the_samples(populations, kind):
    """``docs/ucav.md`` (Performance, *Coarse to fine*): at ``COARSE_STRIDE`` the coarse samples
    and those of the undecided intervals are at most 0.4× of all the samples, on both populations."""
    _, pops = populations
    W = pops[kind]
    starts, ends = np.ascontiguousarray(W[:, :-1].reshape(-1, 3)), np.ascontiguousarray(W[:, 1:].reshape(-1, 3))
    k = sine.COARSE_STRIDE
    _, counts, _, _, fine_x, _ = decide(starts, ends, 0.5, k)
    coarse = int(((counts + k - 1) // k + 1).sum())
    share = (coarse + fine_x.size) / int((counts + 1).sum())
    assert 0.2 < share < 0.4, share


@settings(max_examples=60)
@given(batch=segments(), step=st.sampled_from([0.5, 0.1]), k=st.sampled_from(STRIDES))
def test_the_coarse_samples_are_the_fine_ones_at_their_indices(batch, step, k):
    starts, ends, _, _ = batch
    D = ends - starts
    steps, counts, _ = kernel.segment_pieces(D, np.sqrt((D * D).sum(axis=1)), step)
    n_coarse = np.array([coarse_kernel.coarse_count(n, k) for n in counts])
    cx, cy, cz = coarse_kernel.coarse_points(starts, steps, counts, n_coarse, k, 0, counts.size, int(n_coarse.sum()))
    px, py, pz = sample_points(starts, steps, counts)
    first = np.concatenate([[0], np.cumsum(counts + 1)])
    picks = np.concatenate([first[j] + np.unique(np.append(np.arange(0, counts[j] + 1, k), counts[j]))
                            for j in range(counts.size)])
    assert n_coarse.sum() == picks.size
    assert np.array_equal(cx, px[picks]) and np.array_equal(cy, py[picks]) and np.array_equal(cz, pz[picks])


def test_upper_curvature_is_that_of_the_terrain_interface():
    rng = np.random.default_rng(5)
    starts = rng.uniform(-20, 110, (200, 3))
    ends = rng.uniform(-20, 110, (200, 3))
    ends[:20, :2] = starts[:20, :2]                                    # vertical segments
    ends[20:30, :2] = -starts[20:30, :2]                               # through the origin
    starts[30:35, :2] = 0.0
    ends[30:35, :2] = 0.0                                              # on the cone point
    _, upper = TERRAIN.segment_curvature_bounds(starts, ends)
    D = ends - starts
    mine = np.array([coarse_kernel._upper_curvature(starts[j, 0], starts[j, 1], D[j, 0], D[j, 1], TERRAIN.a, TERRAIN.b)
                     for j in range(200)])
    assert np.array_equal(mine, upper)
    assert np.isinf(mine[30:35]).all()


@pytest.mark.parametrize("kind", ["random", "converged"])
def test_the_coarse_pass_computes_no_more_exact_clearances_and_fast_values_stand_in_at_crossings(populations, kind,
                                                                                         monkeypatch):
    """``docs/ucav.md`` (*Coarse to fine*): the exact float64 clearances are counted (the pure-Python
    form of both passes with a counting clearance). The coarse pass computes at most as many as the
    plain one, and fewer than the two of every piece crossing the surface: an end of sure sign takes
    its fast value (:func:`.sine_fast.crossing_end`)."""
    _, pops = populations
    W = pops[kind]
    starts, ends = np.ascontiguousarray(W[:, :-1].reshape(-1, 3)), np.ascontiguousarray(W[:, 1:].reshape(-1, 3))
    D = ends - starts
    L = np.sqrt((D * D).sum(axis=1))
    steps, counts, pieces = kernel.segment_pieces(D, L, 0.5)
    x, y, z, reach = kernel.sample_points32(starts, steps, counts)
    fast = z - height_f32(x, y, TERRAIN.a, TERRAIN.b)
    error = fast_error_bound(*reach.tolist(), TERRAIN.a, TERRAIN.b)
    m = W.shape[1] - 1
    exclude_start = np.zeros((W.shape[0], m), dtype=bool)
    exclude_start[:, 0] = True
    exclude_end = np.zeros_like(exclude_start)
    exclude_end[:, -1] = True
    exclude_start, exclude_end = exclude_start.ravel(), exclude_end.ravel()
    constants = (TOL, TERRAIN.curvature_bound, TERRAIN.a, TERRAIN.b)
    plain_args = (starts, steps, counts, pieces, fast, error, exclude_start, exclude_end, *constants)
    coarse_args = (starts, D, L, 0.5, exclude_start, exclude_end, *constants, sine.COARSE_STRIDE, sine.COARSE_BLOCK)
    calls = {"plain": 0, "coarse": 0}
    exact = kernel._clearance

    def counted(name, compiled, args):
        def counting(*point):
            calls[name] += 1
            return exact(*point)
        loop = kernel._pieces.py_func  # the loop both passes share, in Python, calling the counting clearance
        with mock.patch.object(kernel, "_clearance", counting), \
                mock.patch.object(kernel, "_crossing_end", kernel._crossing_end.py_func), \
                mock.patch.object(kernel, "_pieces", loop), mock.patch.object(coarse_kernel, "_pieces", loop):
            out = compiled.py_func(*args)
        assert np.array_equal(out, compiled(*args))
        return out

    plain = counted("plain", kernel.under_lengths, plain_args)
    coarse = counted("coarse", coarse_kernel.under_lengths, coarse_args)
    assert np.array_equal(coarse, plain)
    first = np.concatenate([[0], np.cumsum(counts + 1)])
    crossing = 0
    for j in range(counts.size):
        sign = fast[first[j]:first[j + 1]] < 0
        crossing += int(np.count_nonzero(sign[1:] != sign[:-1]))
    assert crossing > 100
    assert calls["coarse"] <= calls["plain"] and calls["coarse"] < crossing, (calls, crossing)


def test_segments_beyond_the_fast_sines_arguments_get_the_plain_bits():
    """Coordinates up to 1e9 map units (arguments of the sines beyond ``sine_fast.ARGUMENT_LIMIT``):
    those segments are decided from exact clearances, the others of the same batch from fast ones;
    the lengths are the plain pass's (which evaluates such samples in double precision)."""
    rng = np.random.default_rng(11)
    starts = np.empty((60, 3))
    ends = np.empty((60, 3))
    for j in range(60):
        centre = rng.choice([0.0, 50.0, 3e7, -2e8, 1e9]) + rng.uniform(-5, 5, 2)
        angle, length = rng.uniform(0, 2 * math.pi), rng.uniform(0.5, 30)
        a, b = centre, centre + length * np.array([math.cos(angle), math.sin(angle)])
        starts[j] = (*a, float(height(*a)) + rng.choice([-1.0, -1e-3, 0.0, 1e-3, 1.0]))
        ends[j] = (*b, float(height(*b)) + rng.choice([-1.0, -1e-3, 0.0, 1e-3, 1.0]))
    exclude_start = rng.random(60) < 0.3
    exclude_end = rng.random(60) < 0.3
    D = ends - starts
    steps, counts, _ = kernel.segment_pieces(D, np.sqrt((D * D).sum(axis=1)), 0.5)
    errors, fast_ok, all_fast = coarse_kernel.segment_errors(starts, steps, counts, TERRAIN.a, TERRAIN.b)
    far = np.abs(starts[:, :2]).max(axis=1) > 1e8
    assert not all_fast and np.array_equal(fast_ok, ~far)
    assert (errors > 0).all()
    for step in (0.5, 0.1):
        plain = under(starts, ends, step, exclude_start, exclude_end, 1)
        assert (plain > 0).any() and (plain == 0).any()
        for k in STRIDES:
            assert np.array_equal(under(starts, ends, step, exclude_start, exclude_end, k), plain)


@pytest.mark.parametrize("k", [1, 4])
@pytest.mark.parametrize("bad", ["nan", "inf", "far apart", "too many samples"])
def test_segments_that_cannot_be_sampled_are_refused_before_any_allocation(k, bad):
    """A non-finite length (a NaN or infinite coordinate, or ends beyond about 1e150 apart) or a
    segment of more than ``MAX_SEGMENT_SAMPLES`` samples: a ``ConfigError`` naming the segment,
    from the compiled passes and the default method alike, instead of a sample count that
    overflows into an allocation the size of the machine's memory."""
    from metaswarm.base.errors import ConfigError
    from metaswarm_ucav.terrain import MAX_SEGMENT_SAMPLES
    starts = np.array([[1.0, 2.0, 0.0], [3.0, 4.0, 1.0]])
    ends = np.array([[5.0, 6.0, 1.0], [7.0, 8.0, 1.0]])
    step = 0.5
    if bad == "nan":
        starts[1, 0] = np.nan
    elif bad == "inf":
        ends[1, 1] = -np.inf
    elif bad == "far apart":
        starts[1, 0], ends[1, 0] = -1e300, 1e300
    else:
        ends[1, 0] = starts[1, 0] + 0.5 * (MAX_SEGMENT_SAMPLES + 10)
    with stride(k), pytest.raises(ConfigError, match="segment 1"):
        TERRAIN.under_length(starts, ends, step, with_error=False)
    with pytest.raises(ConfigError, match="segment 1"):
        TERRAIN.under_length(starts, ends, step, with_error=True)
    for step in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ConfigError, match="step"):
            TERRAIN.under_length(starts[:1], ends[:1], step, with_error=False)


@pytest.mark.parametrize("k", [1, 4])
def test_arrays_of_the_wrong_shape_are_refused_before_the_compiled_passes(k):
    """The compiled passes index their arrays unchecked: exclusions of another length than the
    segments, or ends that are not ``(k, 3)``, are a ``ConfigError``, not a read past an array."""
    from metaswarm.base.errors import ConfigError
    starts = np.array([[1.0, 2.0, 0.0], [3.0, 4.0, 1.0]])
    ends = np.array([[5.0, 6.0, 1.0], [7.0, 8.0, 1.0]])
    with stride(k):
        for exclude in ([True], np.zeros(3, dtype=bool), np.zeros((2, 1), dtype=bool)):
            with pytest.raises(ConfigError, match="exclusions"):
                TERRAIN.under_length(starts, ends, 0.5, exclude_start=exclude, exclude_end=np.zeros(2, bool),
                                     with_error=False)
        with pytest.raises(ConfigError, match="expected starts and ends"):
            TERRAIN.under_length(starts[:, :2], ends[:, :2], 0.5, with_error=False)
        lists = TERRAIN.under_length(starts, ends, 0.5, exclude_start=[True, False], exclude_end=[False, True],
                                     with_error=False)[0]
        arrays = TERRAIN.under_length(starts, ends, 0.5, exclude_start=np.array([True, False]),
                                      exclude_end=np.array([False, True]), with_error=False)[0]
        assert np.array_equal(lists, arrays)
