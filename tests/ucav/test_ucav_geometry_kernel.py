"""The compiled geometry of a cost call gives numpy's bits: the pairwise sum of ``add.reduce``, the
two-lane sum of ``einsum``, the decoding of Section 2.3, the segment vectors, lengths, ``L_traj``,
``A_traj`` and turn checks of :func:`.cost_kernel.path_geometry`, the per-path ``L_inside`` of
:func:`.inside_kernel.inside_totals`, and a whole ``evaluate`` call against the numpy stages."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from metaswarm import get_registry
from metaswarm_ucav import cost_kernel, inside_kernel
from metaswarm_ucav.cost import CostModel, _add, geometry_numpy
from metaswarm_ucav.scenario import bundled_scenario

from test_ucav_sample_blocks import random_paths

CASE1 = bundled_scenario("case1")

#: values of every magnitude, signed zeros, and repeats (degenerate and zero-length segments)
spread_floats = st.one_of(
    st.floats(-1e100, 1e100, allow_nan=False, allow_infinity=False),
    st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e-300, 5e-324, 1e100, -1e100, 0.1, 1 / 3]),
)


def scaled_rows(rng, n, m):
    """``(n, m)`` positive values spread over 16 orders of magnitude (rounding shows in any sum)."""
    return rng.random((n, m)) * 10.0 ** rng.integers(-8, 8, (n, m))


@pytest.mark.parametrize("m", list(range(0, 40)) + [63, 64, 65, 127, 128, 129, 130, 200, 255, 256, 257, 300, 1000])
def test_pairwise_sum_is_numpys_row_sum_at_every_length(m):
    rng = np.random.default_rng(m)
    for n in (1, 3, 150):
        a = scaled_rows(rng, n, m)
        expected = _add(a, axis=1)
        flat = a.reshape(-1)
        got = np.array([cost_kernel.pairwise_sum(flat, k * m, m) for k in range(n)])
        assert np.array_equal(got, expected), (n, m)


@pytest.mark.parametrize("m", list(range(0, 40)) + [63, 64, 65, 81, 127, 128, 129, 300])
def test_einsum_dot_is_numpys_einsum_at_every_length(m):
    rng = np.random.default_rng(1000 + m)
    for n in (1, 4, 150):
        a = scaled_rows(rng, n, m)
        b = rng.standard_normal((n, m)) * 10.0 ** rng.integers(-4, 4, (n, m))
        expected = np.einsum("nm,nm->n", a, b)
        got = np.array([cost_kernel.einsum_dot(a[k], b[k], 0, m) for k in range(n)])
        assert np.array_equal(got, expected), (n, m)


def test_a_summation_order_other_than_numpys_is_told_apart():
    # the checks above can fail: a plain running sum differs from numpy's on these rows
    rng = np.random.default_rng(5)
    a = scaled_rows(rng, 200, 11)
    running = np.array([sum(row.tolist()) for row in a])
    assert not np.array_equal(running, _add(a, axis=1))
    flat = a.reshape(-1)
    sequential_dot = np.array([sum((x * x for x in row.tolist()), 0.0) for row in a])
    assert not np.array_equal(sequential_dot, np.array([cost_kernel.einsum_dot(r, r, 0, 11) for r in a]))
    assert np.array_equal(_add(a, axis=1), [cost_kernel.pairwise_sum(flat, 11 * k, 11) for k in range(200)])


def assert_same_geometry(W, min_radius):
    with np.errstate(all="ignore"):                        # a path of zero length has A_traj = 0/0
        expected = geometry_numpy(W, min_radius)
    got = cost_kernel.path_geometry(W, float(min_radius), W.shape[1] > 2)
    names = ("D", "L", "L_traj", "A_traj", "N_impossible", "starts", "ends")
    for name, e, g in zip(names, expected, got):
        assert e.shape == g.shape and e.dtype == g.dtype, name
        assert np.array_equal(e, g, equal_nan=True), name
        # the same bits, signed zeros included
        assert np.array_equal(np.signbit(e), np.signbit(g)) or name == "N_impossible", name


@st.composite
def polylines(draw):
    n = draw(st.sampled_from([0, 1, 2, 150]) | st.integers(0, 12))
    waypoints = draw(st.integers(0, 80))
    W = draw(hnp.arrays(np.float64, (n, waypoints + 2, 3), elements=spread_floats))
    if n and waypoints and draw(st.booleans()):            # zero-length segments
        k = draw(st.integers(1, waypoints + 1))
        W[:, k] = W[:, k - 1]
    return W


@settings(max_examples=300, deadline=None)
@given(W=polylines(), min_radius=st.sampled_from([0.0, 0.5, 1e-200, 3.0, 1e6]))
def test_path_geometry_is_the_numpy_geometry_bit_for_bit(W, min_radius):
    assert_same_geometry(W, min_radius)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([0, 1, 2, 7, 150]), waypoints=st.integers(0, 80),
       scale=st.sampled_from([1.0, 1e-9, 1e6, 1e90]))
def test_path_geometry_on_ucav_like_and_scaled_paths(seed, n, waypoints, scale):
    W = random_paths(seed, n, waypoints) * scale
    assert_same_geometry(W, CASE1.ucav.min_turn_radius * scale)


def test_path_geometry_on_long_paths_past_numpys_pairwise_blocks():
    for waypoints in (127, 128, 200, 400):
        assert_same_geometry(random_paths(waypoints, 5, waypoints), 1.0)


def test_path_geometry_counts_a_turn_back_and_a_zero_length_segment_as_impossible():
    W = np.array([[[0, 0, 0], [1, 0, 0], [0, 0, 0], [0, 0, 0], [2, 0, 0]]], dtype=float)
    n_impossible = cost_kernel.path_geometry(W, 0.1, True)[4]
    assert n_impossible.tolist() == [3]       # the turn back at w1, and both ends of the zero segment
    none_checked = cost_kernel.path_geometry(W, 0.1, False)[4]
    assert none_checked.tolist() == [0]


@pytest.mark.parametrize("D", [1, 2, 10, 37, 80])
def test_compiled_decoding_is_the_numpy_decoding(D):
    problem = get_registry().make_problem("ucav-case1", waypoints=D)
    rng = np.random.default_rng(D)
    lo, hi = problem.lower, problem.upper
    for n in (0, 1, 2, 150):
        inside = lo + rng.random((n, problem.dimension)) * (hi - lo)
        outside = rng.standard_normal((n, problem.dimension)) * 10.0 ** rng.integers(-5, 60, (n, problem.dimension))
        for X in (inside, outside, np.asfortranarray(inside)):
            assert np.array_equal(problem.polylines(X), problem.polylines_numpy(X))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([1, 2, 150]) | st.integers(0, 20),
       waypoints=st.integers(0, 40))
def test_inside_totals_are_numpys_sums_of_the_segment_lengths(seed, n, waypoints):
    model = CostModel(CASE1)
    W = random_paths(seed, n, waypoints)
    D, L, *_ = geometry_numpy(W, model.min_radius)
    per_segment = inside_kernel.inside_lengths(W, D, L, *model._zones, model.speed)
    totals = inside_kernel.inside_totals(W, D, L, model._zone_table, model.speed)
    assert np.array_equal(totals, _add(per_segment, axis=1))
    if n and waypoints:
        assert np.any(totals > 0) or not np.any(per_segment > 0)


def numpy_constrained(model, W, step, with_total):
    """:meth:`CostModel._constrained` with every stage in numpy: the geometry of
    :func:`geometry_numpy`, ``L_inside`` summed by numpy."""
    n, p, _ = W.shape
    D, L, L_traj, *_ = geometry_numpy(W, model.min_radius)
    inside = model._inside
    model._inside = lambda W_, D_, L_: (
        np.zeros(L_.shape[0]) if model.zone_count == 0
        else _add(inside_kernel.inside_lengths(W_, D_, L_, *model._zones, model.speed), axis=1))
    try:
        L_traj, A_traj, L_inside, L_under, _, n_impossible = model._evaluate(W, D, L, step, False, L_traj)
    finally:
        del model._inside
    return cost_kernel.objective_and_constraints(
        L_traj, A_traj, L_inside, L_under, n_impossible, float(model.L_ST), float(model.z_min),
        float(model.z_max - model.z_min), float(model.diameter_sum), float(model.max_length), max(p - 2, 1),
        float(model.penalty), with_total)


@pytest.mark.parametrize("D", [1, 10, 40, 80])
def test_an_evaluate_call_gives_the_bits_of_the_numpy_stages_on_ucav_populations(D):
    problem = get_registry().make_problem("ucav-case1", waypoints=D)
    model, step = problem.cost, problem.sample_step
    rng = np.random.default_rng(D)
    lo, hi = problem.lower, problem.upper
    centre = lo + 0.5 * (hi - lo)
    populations = {
        "random": lo + rng.random((150, problem.dimension)) * (hi - lo),
        "converged": np.clip(centre + rng.normal(0.0, 0.01, (150, problem.dimension)) * (hi - lo), lo, hi),
    }
    for X in populations.values():
        for n in (1, 2, 10, 150):
            W = problem.polylines_numpy(X[:n])
            objective, G, F = numpy_constrained(model, W, step, True)
            evaluation = problem.evaluate(X[:n])
            assert np.array_equal(evaluation.costs, objective)
            assert np.array_equal(evaluation.ineq, G)
            assert np.array_equal(problem.total(X[:n]), F)
            terms = problem.terms(X[:n])
            assert np.array_equal(terms.length + terms.altitude + terms.danger, objective)
            assert np.array_equal(terms.total, F)


def test_a_batch_of_another_dtype_takes_the_numpy_stages():
    model = CostModel(CASE1)
    W = random_paths(4, 6, 5)
    as_float32 = W.astype(np.float32)
    for got, expected in zip(model.geometry(as_float32), geometry_numpy(as_float32, model.min_radius)):
        assert got.dtype == expected.dtype and np.array_equal(got, expected, equal_nan=True)
    objective, G = model.constrained(as_float32)
    assert objective.shape == (6,) and G.shape == (6, 3) and np.isfinite(objective).all()


def inside_segment_reference(ax, ay, dx, dy, length, t0, zones):
    """The inside length of one segment, every zone's roots computed (no pair skipped before its
    discriminant), union by sorting: the operations of :func:`.inside_kernel.inside_lengths`."""
    import math
    inv = 1.0 / length if length > 0 else 0.0
    dxs, dys = dx * inv, dy * inv
    intervals = []
    for zx, zy, zr2, zvx, zvy, zux, zuy in zones.T.tolist():
        ux, uy = dxs - zux, dys - zuy
        px, py = ax - zx - zvx * t0, ay - zy - zvy * t0
        qa, qb, qc = ux * ux + uy * uy, px * ux + py * uy, px * px + py * py - zr2
        disc = qb * qb - qa * qc
        if disc > 0 and qa > 0:
            w = -(math.copysign(math.sqrt(disc), qb) + qb)
            r1, r2 = w / qa, qc / w
            a, b = max(min(r1, r2), 0.0), min(max(r1, r2), length)
        elif qa == 0 and qc < 0:
            a, b = 0.0, length
        else:
            continue
        if b - a > 0:
            intervals.append((a, a + (b - a)))
    if len(intervals) <= 1:
        return intervals[0][1] - intervals[0][0] if intervals else 0.0
    intervals.sort(key=lambda iv: iv[0])
    total = reach = 0.0
    for lo, hi in intervals:
        total += max(0.0, hi - max(lo, reach))
        reach = max(reach, hi)
    return total


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 6), waypoints=st.integers(0, 12))
def test_inside_lengths_skip_only_pairs_whose_roots_give_nothing(seed, n, waypoints):
    model = CostModel(CASE1)
    W = random_paths(seed, n, waypoints)
    D, L, *_ = geometry_numpy(W, model.min_radius)
    got = inside_kernel.inside_lengths(W, D, L, *model._zones, model.speed)
    for k in range(n):
        cum = 0.0
        for j in range(L.shape[1]):
            cum += L[k, j]
            t0 = (cum - L[k, j]) / model.speed
            expected = inside_segment_reference(W[k, j, 0], W[k, j, 1], D[k, j, 0], D[k, j, 1], L[k, j], t0,
                                                model._zone_table)
            assert got[k, j] == expected


@pytest.mark.parametrize("n, waypoints", [(400, 2), (300, 10), (40, 80)])
def test_inside_lengths_over_several_blocks_of_segments_are_the_reference(n, waypoints):
    """Batches of more segments than one block of the compiled pass (``inside_kernel._BLOCK``), with
    paths that cross the zones: every segment's length is the one-pair-at-a-time reference."""
    model = CostModel(CASE1)
    W = random_paths(n + waypoints, n, waypoints)
    D, L, *_ = geometry_numpy(W, model.min_radius)
    assert n * L.shape[1] > inside_kernel._BLOCK
    got = inside_kernel.inside_lengths(W, D, L, *model._zones, model.speed)
    assert (got > 0).sum() > 20
    for k in range(n):
        cum = 0.0
        for j in range(L.shape[1]):
            cum += L[k, j]
            t0 = (cum - L[k, j]) / model.speed
            assert got[k, j] == inside_segment_reference(W[k, j, 0], W[k, j, 1], D[k, j, 0], D[k, j, 1], L[k, j], t0,
                                                         model._zone_table)


def test_the_compiled_geometry_is_checked_once_against_numpy_and_used_only_if_it_matches(monkeypatch):
    from metaswarm_ucav import cost
    assert cost.compiled_geometry_is_numpys()            # numpy's x86-64 orders, reproduced
    exact = cost_kernel.path_geometry

    def sequential_sums(W, min_radius, with_connections):   # a running sum instead of numpy's pairwise one
        D, L, L_traj, *rest = exact(W, min_radius, with_connections)
        return (D, L, np.array([sum(row.tolist()) for row in L]), *rest)

    monkeypatch.setattr(cost_kernel, "path_geometry", sequential_sums)
    assert not cost.compiled_geometry_is_numpys.__wrapped__()
    monkeypatch.setattr(cost, "compiled_geometry_is_numpys", lambda: False)
    model = CostModel(CASE1)
    W = random_paths(9, 30, 10)
    for got, expected in zip(model.geometry(W), geometry_numpy(W, model.min_radius)):
        assert np.array_equal(got, expected)


@pytest.mark.parametrize("inside", [True, False])
def test_a_relative_velocity_whose_square_underflows_counts_as_none(inside):
    """|u|² underflows to 0 while (p·u)² does not (a zone moving at 1e-170 of the UCAV's speed, a
    vertical segment 1e10 units away, the zone approaching): a constant offset, inside all along or not at all, where
    the roots would divide by zero."""
    d = 1e10
    W = np.array([[[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]]])
    D = W[:, 1:] - W[:, :-1]
    L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
    radius = 2 * d if inside else d / 2
    zones = [np.array([v]) for v in (-d, 0.0, radius * radius, 1e-170, 0.0, 1e-170, 0.0)]  # (p·u < 0)
    got = inside_kernel.inside_lengths(W, D, L, *zones, 1.0)
    assert got[0, 0] == (1.0 if inside else 0.0)
    assert inside_segment_reference(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, np.array(zones)) == got[0, 0]
