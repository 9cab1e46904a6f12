"""The UCAV cost, Eq. (2): hand-computable cases, exact L_inside, sampling, ranges, batches."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from metaswarm.base.errors import ConfigError
from metaswarm_ucav.cost import TERM_KEYS, CostModel, evaluate_polylines
from metaswarm_ucav.problem import UcavProblem
from metaswarm_ucav.reference import path_cost
from metaswarm_ucav.scenario import Scenario, bundled_scenario
from metaswarm_ucav.terrain import SineTerrain, Terrain, fast_error_bound, height, height_f32

HIGH = dict(start=(10, 16, 10), target=(55, 100, 10))   # above the terrain (|z| <= 4): no U2, no collision
S_HIGH, T_HIGH = np.array([10.0, 16, 10]), np.array([55.0, 100, 10])
L_HIGH = float(np.linalg.norm(T_HIGH - S_HIGH))
U_HIGH = (T_HIGH - S_HIGH) / L_HIGH


def along(s, z=10.0):
    """The point at horizontal distance s along S–T (scenario HIGH)."""
    p = S_HIGH + s * U_HIGH
    p[2] = z
    return p


def zone_at(s, r, velocity=(0.0, 0.0)):
    p = along(s)
    return {"center": [float(p[0]), float(p[1])], "radius": r, "velocity": list(velocity)}


def straight(scenario):
    return np.array([scenario.start_point, scenario.target_point])


# ------------------------------------------------------------------------------ hand-computable
def test_straight_path_through_a_fixed_zone_center_is_inside_2r():
    s = Scenario(**HIGH, zones=[zone_at(40.0, 6.0)])
    t = evaluate_polylines(s, straight(s)).row()
    assert t["L_inside"] == pytest.approx(12.0, abs=1e-9)
    assert t["danger"] == pytest.approx(12.0 / 12.0)


def test_inside_length_is_measured_along_the_3d_path():
    s = Scenario(start=(10, 16, 4), target=(55, 100, 24), zones=[zone_at(40.0, 6.0)])
    W = straight(s)
    horizontal = np.linalg.norm(W[1, :2] - W[0, :2])
    t = evaluate_polylines(s, W).row()
    assert t["L_inside"] == pytest.approx(12.0 * t["L_traj"] / horizontal, abs=1e-9)


@pytest.mark.parametrize("v", [0.5, -0.5, 0.25])
def test_zone_moving_along_the_path(v):
    """A zone moving along S–T with speed v towards S (v < 0: away from S) meets the UCAV
    (speed 1) while |t(1 + v) − c0| < r: an inside length of 2r / (1 + v)."""
    c0, r = 30.0, 5.0                     # the meeting ends before T for every v here
    s = Scenario(**HIGH, zones=[zone_at(c0, r, velocity=(-v * U_HIGH[0], -v * U_HIGH[1]))])
    t = evaluate_polylines(s, straight(s)).row()
    assert t["L_inside"] == pytest.approx(2 * r / (1 + v), abs=1e-9)


def test_zone_moving_with_the_ucav_is_never_reached():
    s = Scenario(**HIGH, zones=[zone_at(30.0, 5.0, velocity=(U_HIGH[0], U_HIGH[1]))])
    assert evaluate_polylines(s, straight(s)).row()["L_inside"] == 0.0
    s2 = Scenario(**HIGH, zones=[zone_at(30.0, 5.0, velocity=(2 * U_HIGH[0], 2 * U_HIGH[1]))])
    assert evaluate_polylines(s2, straight(s2)).row()["L_inside"] == 0.0


def test_overlapping_zones_count_once_U10():
    s = Scenario(**HIGH, zones=[zone_at(40.0, 5.0), zone_at(46.0, 5.0), zone_at(80.0, 2.0)])
    t = evaluate_polylines(s, straight(s)).row()
    assert t["L_inside"] == pytest.approx(16.0 + 4.0, abs=1e-9)   # [35, 51] and [78, 82]
    assert t["danger"] == pytest.approx(20.0 / 24.0)


def test_vertical_segment_inside_a_fixed_zone_counts_whole():
    """A climb on the spot at a fixed zone's center (no horizontal motion relative to the zone)
    is inside all along; the legs to and from the center are inside for r horizontally."""
    s = Scenario(**HIGH, zones=[zone_at(40.0, 5.0)])
    c = along(40.0)
    W = np.array([S_HIGH, c, c + [0, 0, 6.0], c + [0, 0, 6.0], T_HIGH])   # with a zero-length segment
    t = evaluate_polylines(s, W).row()
    rest = L_HIGH - 40.0
    assert t["L_inside"] == pytest.approx(5 + 6 + 5 * math.hypot(1, 6 / rest), abs=1e-9)
    assert t["N_impossible"] == 3   # both ends of the zero-length segment (U11); the turn up at c: R = 3 < 4
    assert t["N_impossible"] == path_cost(s, W)["N_impossible"]


def test_spec_inside_lengths_of_case1_on_the_straight_path():
    case1 = bundled_scenario("case1")
    W = straight(case1)
    each = [evaluate_polylines(case1.with_overrides(zones=[z.model_dump()]), W).row()["L_inside"] for z in case1.zones]
    assert each == pytest.approx([11.4, 8.5, 5.9, 13.9, 8.0], abs=0.06)
    union = evaluate_polylines(case1, W).row()["L_inside"]
    assert max(each) < union < sum(each)


def test_straight_path_costs():
    s = Scenario(**HIGH)
    t = evaluate_polylines(s, straight(s)).row()
    assert t["length"] == 0.0 and t["danger"] == 0.0 and t["N_total"] == 0 and t["smoothing"] == 0.0
    assert t["L_traj"] == t["L_ST"] == pytest.approx(L_HIGH)
    z_min, z_max = s.z_limits
    assert t["altitude"] == pytest.approx((10 - z_min) / (z_max - z_min))
    # collinear interior points change nothing but N_total
    W = np.array([along(0), along(30), along(60), along(L_HIGH)])
    t2 = evaluate_polylines(s, W).row()
    assert t2["length"] == pytest.approx(0.0, abs=1e-15) and t2["N_total"] == 2 and t2["N_impossible"] == 0
    assert t2["total"] == pytest.approx(t["total"])


def test_altitude_is_the_exact_length_weighted_mean():
    s = Scenario(**HIGH)
    W = np.array([S_HIGH, along(50, z=20.0), T_HIGH])
    L1, L2 = np.linalg.norm(W[1] - W[0]), np.linalg.norm(W[2] - W[1])
    t = evaluate_polylines(s, W).row()
    assert t["A_traj"] == pytest.approx((L1 * 15 + L2 * 15) / (L1 + L2))
    assert t["L_traj"] == pytest.approx(L1 + L2)
    assert t["length"] == pytest.approx(1 - L_HIGH / (L1 + L2))


def test_power_penalty_beyond_the_range_U6():
    s = Scenario(**HIGH)
    detour = along(45.0)
    detour[:2] += 60 * np.array([-U_HIGH[1], U_HIGH[0]])
    W = np.array([S_HIGH, detour, T_HIGH])
    t = evaluate_polylines(s, W).row()
    L = np.linalg.norm(W[1] - W[0]) + np.linalg.norm(W[2] - W[1])
    assert L > 1.5 * L_HIGH
    assert t["L_nf"] == pytest.approx(L - 1.5 * L_HIGH)
    assert t["power"] == pytest.approx(5 + (L - 1.5 * L_HIGH) / L)
    assert not t["feasible"]


def test_smoothing_penalty_counts_impossible_connections():
    """At w1 the path turns almost straight back: R = 0.5·25·tan(β/2) with cos β = 0.9985, far
    below 4; at w2 (β ≈ 42.5°) R ≈ 4.9 fits; at w3 the turn is gentle."""
    s = Scenario(**HIGH)
    side = np.array([-U_HIGH[1], U_HIGH[0], 0.0])
    W = np.array([S_HIGH, along(30) + 20 * side, along(10) + 5 * side, along(60), T_HIGH])
    t = evaluate_polylines(s, W).row()
    assert t["N_total"] == 3 and t["N_impossible"] == 1 == path_cost(s, W)["N_impossible"]
    assert t["smoothing"] == pytest.approx(5 + 1 / 3)
    relaxed = Scenario(**HIGH, ucav={"min_turn_radius": 0.3})
    assert evaluate_polylines(relaxed, W).row()["N_impossible"] == 0


def test_collision_sampling_converges_to_the_exact_length():
    """A straight dive under a known terrain crossing: L_under at shrinking steps converges, within
    about one step per crossing (U12), to a very fine midpoint estimate."""
    s = Scenario()
    S, T = s.start_point, s.target_point
    mid = 0.5 * (S + T)
    mid[2] = -6.0
    W = np.array([S, mid, T])
    fine = _under_by_midpoints(s, W, 400_000)
    crossings = 2
    for step in (1.0, 0.5, 0.1, 0.01):
        got = evaluate_polylines(s, W, step).row()["L_under"]
        assert abs(got - fine) <= crossings * step + 1e-6, step
    t = evaluate_polylines(s, W, 0.5).row()
    assert t["collision"] == pytest.approx(5 + t["L_under"] / t["L_traj"])


def _under_by_midpoints(s, W, n):
    seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
    total = 0.0
    for j, L in enumerate(seg):
        u = (np.arange(n) + 0.5) / n
        p = W[j] + u[:, None] * (W[j + 1] - W[j])
        total += L * np.mean(p[:, 2] < height(p[:, 0], p[:, 1]))
    return total


def test_endpoints_on_the_terrain_are_not_under_it():
    """S and T raised onto the terrain (U2) have clearance 0; a path that climbs away from S and
    dives onto T steeply is never below the ground, and the endpoints themselves do not count."""
    s = Scenario(target=(55, 100, -10))
    S, T = s.start_point, s.target_point
    assert S[2] == height(*S[:2]) and T[2] == height(*T[:2])
    W = np.array([S, S + [0.2, 0.3, 6.0], T + [-0.2, -0.3, 6.0], T])
    for step in (0.5, 0.01):
        t = evaluate_polylines(s, W, step).row()
        assert t["L_under"] == 0.0 and t["collision"] == 0.0


# ------------------------------------------------------------------------------ properties
def random_paths(scenario, n, k, seed, spread=30.0):
    """n polylines with k interior points around the S–T line, altitudes across [Z_min, Z_max]."""
    rng = np.random.default_rng(seed)
    S, T = scenario.start_point, scenario.target_point
    frac = np.sort(rng.random((n, k)), axis=1)
    W = np.empty((n, k + 2, 3))
    W[:, 0], W[:, -1] = S, T
    W[:, 1:-1] = S + frac[..., None] * (T - S)
    W[:, 1:-1, :2] += rng.uniform(-spread, spread, (n, k, 2))
    z_min, z_max = scenario.z_limits
    W[:, 1:-1, 2] = rng.uniform(z_min, z_max, (n, k))
    return W


def random_zones(rng, count):
    return [{"center": [float(rng.uniform(10, 90)), float(rng.uniform(30, 90))], "radius": float(rng.uniform(2, 12)),
             "velocity": [float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.4, 0.4))]} for _ in range(count)]


@settings(max_examples=25)
@given(case=st.sampled_from(["case1", "case2", "case3"]), seed=st.integers(0, 2**32 - 1))
def test_term_ranges_inside_the_bounds(case, seed):
    p = UcavProblem(bundled_scenario(case))
    rng = np.random.default_rng(seed)
    X = p.lower + rng.random((40, p.dimension)) * (p.upper - p.lower)
    X[:5] = np.clip(X[:5], p.lower, p.lower + 1e-3 * (p.upper - p.lower))   # corners of the box
    t = p.terms(X)
    P = p.scenario.penalty
    for name in ("length", "altitude", "danger"):
        v = getattr(t, name)
        assert np.all((v >= 0) & (v <= 1)), name
    for name in ("power", "collision", "smoothing"):
        v = getattr(t, name)
        assert np.all((v == 0) | ((v >= P) & (v <= P + 1))), name
    parts = t.length + t.altitude + t.danger + t.power + t.collision + t.smoothing
    assert np.allclose(t.total, parts, rtol=0, atol=1e-12)
    feasible = (t.power == 0) & (t.collision == 0) & (t.smoothing == 0)
    assert np.array_equal(t.feasible, feasible)
    assert np.all(t.total[feasible] <= 3)
    assert np.all(t.total[~feasible] >= P)


@settings(max_examples=30)
@given(seed=st.integers(0, 2**32 - 1), zones=st.integers(1, 6), k=st.integers(0, 6))
def test_exact_inside_length_matches_fine_sampling(seed, zones, k):
    rng = np.random.default_rng(seed)
    s = Scenario(**HIGH, zones=[z for z in random_zones(rng, 12) if _outside_at_zero(z)][:zones])
    W = random_paths(s, 3, k, seed)
    exact = evaluate_polylines(s, W).L_inside
    n = 20_000
    for i in range(3):
        seg = np.linalg.norm(np.diff(W[i], axis=0), axis=1)
        cum = np.concatenate([[0], np.cumsum(seg)])
        u = (np.arange(n) + 0.5) / n * cum[-1]                 # midpoints in arc length
        pts = np.stack([np.interp(u, cum, W[i][:, c]) for c in range(3)], axis=1)
        inside = np.zeros(n, bool)
        for z in s.zones:
            c = z.center_at(u / s.ucav.speed)
            inside |= np.hypot(*(pts[:, :2] - c).T) < z.radius
        sampled = inside.mean() * cum[-1]
        boundaries = 2 * len(s.zones) * (k + 1)
        assert abs(exact[i] - sampled) <= boundaries * cum[-1] / n + 1e-9


def _outside_at_zero(z):
    return all(math.dist(p[:2], z["center"]) >= z["radius"] for p in (S_HIGH, T_HIGH))


@settings(max_examples=20)
@given(case=st.sampled_from(["case1", "case2", "case3"]), seed=st.integers(0, 2**32 - 1),
       k=st.integers(0, 12), step=st.sampled_from([0.5, 0.3, 1.7]))
def test_batch_equals_the_per_path_reference(case, seed, k, step):
    s = bundled_scenario(case)
    W = random_paths(s, 12, k, seed)
    t = evaluate_polylines(s, W, step)
    for i in range(W.shape[0]):
        ref = path_cost(s, W[i], step)
        got = t.row(i)
        if got["L_under"] != pytest.approx(ref["L_under"], rel=1e-9, abs=1e-9):
            moved = _crossing_share_movement(s, W[i], step)
            # certification found a dip between two samples that plain sampling misses (U12), or
            # the approximate ends of crossing pieces moved their shares within their bound
            assert (got["L_under"] > ref["L_under"] and not got["feasible"]
                    or abs(got["L_under"] - ref["L_under"]) <= 1e-9 * (1 + ref["L_under"]) + moved)
            assert got["feasible"] == ref["feasible"] or got["L_under"] > ref["L_under"]
            ref = {**ref, **{k: got[k] for k in ("L_under", "collision", "total", "feasible")}}
        for key in TERM_KEYS:
            if key == "L_under_error":
                assert 0 <= got[key] <= got["L_traj"]
            elif isinstance(ref[key], (bool, int)):
                assert got[key] == ref[key], key
            else:
                assert got[key] == pytest.approx(ref[key], rel=1e-9, abs=1e-9), key


@settings(max_examples=15)
@given(seed=st.integers(0, 2**32 - 1))
@example(seed=1729)
def test_paths_grazing_the_terrain_match_the_double_precision_terrain(seed):
    """Waypoints a hair above or below the ground: the single-precision pre-check of Eq. (1)
    must not change the result, which equals that of the same certified algorithm on the
    double-precision terrain; plain sampling (the reference) never finds more below it, beyond
    what the crossing pieces' approximate end values may move their shares (the bound
    :meth:`.Terrain.crossing_clearance` documents; seed 1729: a piece from 3.8e-6 above to 1e-7
    below, its fast ends 1e-11 off, moves by 8e-7)."""
    s = bundled_scenario("case1")
    W = random_paths(s, 10, 8, seed)
    rng = np.random.default_rng(seed)
    ground = height(W[:, 1:-1, 0], W[:, 1:-1, 1])
    # (offsets clear of the touching tolerance 1e-9, where rounding may decide either way)
    W[:, 1:-1, 2] = ground + rng.choice([-1e-7, -3e-9, 0.0, 3e-9, 1e-7, 1e-3], size=ground.shape)
    t = evaluate_polylines(s, W, 0.5)
    exact = CostModel(s)
    exact.terrain = _DoubleSineTerrain(s.terrain.a, s.terrain.b)
    e = exact.terms(W, 0.5)
    assert np.allclose(t.L_under, e.L_under, rtol=1e-9, atol=1e-12)
    assert np.array_equal(t.feasible, e.feasible)
    ref = np.array([path_cost(s, w, 0.5)["L_under"] for w in W])
    moved = np.array([_crossing_share_movement(s, w, 0.5) for w in W])
    assert np.all(t.L_under >= ref - 1e-9 * (1 + ref) - moved)  # certified: sampled dips and more
    assert np.all((ref > 0) <= (t.L_under > 0))


def _crossing_share_movement(s, W, step):
    """The bound of how far the approximate end values of a polyline's crossing pieces (one end
    below, sampled as :func:`.reference.path_cost` samples) may move their shares of its
    ``L_under``: ``max(gap0, gap1) / (|g0| + |g1|)`` of each such piece, with the gaps
    :meth:`.Terrain.crossing_clearance` gives."""
    terrain, tolerance = s.terrain_model, s.terrain.clearance_tolerance
    moved = 0.0
    for j in range(W.shape[0] - 1):
        A, B = W[j], W[j + 1]
        n = max(1, math.ceil(math.dist(A, B) / step))
        points = A + (np.arange(n + 1) / n)[:, None] * (B - A)
        g = points[:, 2] - terrain.height(points[:, 0], points[:, 1])
        g[(g < 0) & (g >= -tolerance)] = 0.0
        excluded = np.zeros(n + 1, dtype=bool)
        excluded[0], excluded[-1] = j == 0, j == W.shape[0] - 2
        g[excluded] = np.maximum(g[excluded], 0.0)
        cross = np.flatnonzero((g[:-1] < 0) != (g[1:] < 0))
        if cross.size:
            ends = np.concatenate([cross, cross + 1])
            _, gaps = terrain.crossing_clearance(points[ends], g[ends], excluded[ends], tolerance)
            gap = np.maximum(gaps[:cross.size], gaps[cross.size:])
            moved += float(np.sum(gap / (np.abs(g[cross]) + np.abs(g[cross + 1])))) * math.dist(A, B) / n
    return moved


class _DoubleSineTerrain(SineTerrain):
    """Eq. (1) with the generic (double-precision) sampling of :class:`Terrain`."""

    sample_clearance = Terrain.sample_clearance


@settings(max_examples=20)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 30), k=st.integers(0, 10))
def test_batch_equals_one_by_one_and_chunking_changes_nothing(seed, n, k):
    s = bundled_scenario("case2")
    W = random_paths(s, n, k, seed)
    whole = CostModel(s)
    tiny = CostModel(s)
    tiny.chunk_points = 64          # forces many chunks (at least one path each)
    tiny.chunk_paths = 3
    a, b = whole.terms(W), tiny.terms(W)
    for key in TERM_KEYS:
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    rows = [whole.terms(W[i : i + 1]).total[0] for i in range(n)]
    assert np.array_equal(a.total, np.array(rows))


def test_chunks_bound_the_samples_per_chunk():
    s = bundled_scenario("case1")
    W = random_paths(s, 500, 10, 3)
    cm = CostModel(s)
    cm.chunk_points = 5000
    D = np.diff(W, axis=1)
    L = np.linalg.norm(D, axis=2)
    points = np.maximum(1, np.ceil(L / 0.5)).sum(axis=1) + 1
    chunks = list(cm._chunks(L, 0.5))
    assert chunks[0][0] == 0 and chunks[-1][1] == 500
    assert all(a[1] == b[0] for a, b in zip(chunks, chunks[1:]))
    assert all(points[lo:hi].sum() <= 5000 or hi - lo == 1 for lo, hi in chunks)
    assert len(chunks) > 5
    # each chunk as large as it may be: one more path would break the bound on samples
    assert all(points[lo:hi + 1].sum() > 5000 for lo, hi in chunks[:-1])
    # and the bound on paths: 500 paths of few samples, at most 64 a chunk, all but the last full
    cm.chunk_points, cm.chunk_paths = 1 << 30, 64
    by_paths = list(cm._chunks(L, 0.5))
    assert [hi - lo for lo, hi in by_paths] == [64] * 7 + [52]
    # one path, or a batch within both bounds, is one chunk
    assert list(cm._chunks(L[:1], 0.5)) == [(0, 1)]
    assert list(cm._chunks(L[:64], 0.5)) == [(0, 64)]
    with pytest.raises(ConfigError, match="collision samples at sample_step 1e-06; at most 16,777,215"):
        list(cm._chunks(L, 1e-6))


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([1.0, 10.0, 300.0]),
       a=st.floats(-1, 1), b=st.floats(-1, 1))
def test_single_precision_terrain_stays_within_its_bound(seed, scale, a, b):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-scale, scale, 5000)
    y = rng.uniform(-scale, scale, 5000)
    z = rng.uniform(-4, 4, 5000)
    x32, y32, z32 = x.astype(np.float32), y.astype(np.float32), z.astype(np.float32)
    g32 = z32 - height_f32(x32.copy(), y32.copy(), a, b)
    g = z - height(x, y, a, b)
    bound = fast_error_bound(np.abs(x).max(), np.abs(y).max(), np.abs(z).max(), a, b)
    assert np.abs(g32 - g).max() <= bound


@pytest.mark.parametrize("bad, message", [
    (np.zeros((5, 2)), "expected shape"),
    ([[10, 16, 0]], "expected shape"),
    ([[10, 16, 0], [55, 100, float("nan")]], "finite"),
    ([[11, 16, 0], [55, 100, 0]], "first point must be the start S"),
    ([[10, 16, 0], [55, 101, 0]], "last point must be the target T"),
    ([[10, 16, 3], [55, 100, 0]], "first point must be the start S"),
    ("abc", "list of [x, y, z]"),
])
def test_bad_polylines_give_a_clear_error(bad, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[")):
        evaluate_polylines(bundled_scenario("case1"), bad)


def test_rows_with_non_finite_coordinates_cost_nan():
    p = UcavProblem(bundled_scenario("case1"))
    X = np.random.default_rng(0).uniform(p.lower, p.upper, (4, 20))
    X[1, 3], X[2, 12] = np.nan, np.inf
    t = p.terms(X)
    assert np.isnan(t.total[[1, 2]]).all() and np.isfinite(t.total[[0, 3]]).all()
    assert not t.feasible[[1, 2]].any()
    assert np.array_equal(t.total[[0, 3]], p.total(X[[0, 3]]))


def test_too_many_samples_is_an_error_not_a_crash():
    s = bundled_scenario("case1")
    with pytest.raises(ConfigError, match="collision samples at sample_step 1e-07"):
        evaluate_polylines(s, straight(s), 1e-7)
    with pytest.raises(ConfigError, match="sample_step = 1e-06 is too small"):
        UcavProblem(s, 1e-6)


def test_endpoints_may_be_given_raised_or_as_in_the_scenario():
    s = bundled_scenario("case1")
    raw = [list(s.start), list(s.target)]
    raised = [s.start_point.tolist(), s.target_point.tolist()]
    assert evaluate_polylines(s, raw).row() == evaluate_polylines(s, raised).row()
    with pytest.raises(ConfigError, match="sample_step"):
        evaluate_polylines(s, raised, 0)


def test_endpoints_within_the_tolerance_are_snapped_to_the_raised_ones():
    from metaswarm_ucav.cost import as_polylines

    s = bundled_scenario("case1")
    S, T = s.start_point, s.target_point
    near = np.array([S + [4e-7, -4e-7, 0.0], [30.0, 50.0, 5.0], T + [-4e-7, 0.0, 4e-7]])
    W = as_polylines(s, near)
    assert W.shape == (1, 3, 3) and np.array_equal(W[0, 0], S) and np.array_equal(W[0, -1], T)
    assert np.array_equal(W[0, 1], [30.0, 50.0, 5.0])
    assert np.array_equal(as_polylines(s, [[10, 16, 4e-7], [55, 100, -4e-7]])[0], [S, T])  # the scenario's z
    batch = as_polylines(s, np.stack([near, near]))  # a batch: every path checked and snapped
    assert batch.shape == (2, 3, 3) and np.array_equal(batch[1, 0], S)
    for point, which in ((S + [2e-6, 0, 0], "first"), (S + [0, 2e-6, 0], "first"), (S + [0, 0, 0.1], "first")):
        with pytest.raises(ConfigError, match=f"the {which} point must be the start S"):
            as_polylines(s, [point, T])
    with pytest.raises(ConfigError, match="the last point must be the target T"):
        as_polylines(s, [S, T + [0, 2e-6, 0]])
    assert np.array_equal(as_polylines(s, [S + [2e-6, 0, 0], T], tolerance=1e-5)[0, 0], S)
    with pytest.raises(ConfigError, match="a coordinate is 2e\\+100 map units from the origin; at most 1e\\+100"):
        as_polylines(s, [S, [2e100, 0, 0], T])
    assert as_polylines(s, [S, [1e100, 0, 0], T]).shape == (1, 3, 3)


@pytest.mark.parametrize(
    "zone_y, expected",
    [(26.0, 20.0), (6.0, 0.0)],  # start on the circle heading in: a whole diameter; heading out: nothing
)
def test_segment_starting_exactly_on_a_zone_circle(zone_y, expected):
    """S = (10, 16) lies exactly on the circle of radius 10 around (10, 26) (or (10, 6)); the path
    runs straight up the y axis. Heading into the zone it is inside for the whole diameter
    (the root at s = 0 counts as the entry); heading away, for no length at all."""
    s = Scenario(start=(10, 16, 10), target=(10, 100, 10), zones=[{"center": [10.0, zone_y], "radius": 10.0}])
    t = evaluate_polylines(s, straight(s)).row()
    assert t["L_inside"] == pytest.approx(expected, abs=1e-9)


def test_segment_starting_on_the_circle_of_a_zone_moving_away():
    """The zone moves with the UCAV's direction at half its speed: the UCAV enters at s = 0 from
    the circle and leaves it after 2r / (1 − 1/2) = 4r."""
    s = Scenario(start=(10, 16, 10), target=(10, 100, 10),
                 zones=[{"center": [10.0, 21.0], "radius": 5.0, "velocity": [0.0, 0.5]}])
    assert evaluate_polylines(s, straight(s)).row()["L_inside"] == pytest.approx(20.0, abs=1e-9)


def test_rows_with_non_finite_coordinates_keep_counts_at_zero_and_the_rest_nan():
    """The terms of an invalid row: NaN for every real-valued term, 0 for the counts, not feasible."""
    p = UcavProblem(bundled_scenario("case1"))
    X = np.random.default_rng(1).uniform(p.lower, p.upper, (3, 20))
    X[1, 0] = np.nan
    t = p.terms(X)
    good = p.terms(X[[0, 2]])
    for key in ("length", "altitude", "danger", "total", "L_traj", "L_inside", "L_under", "L_nf"):
        values = getattr(t, key)
        assert np.isnan(values[1]) and np.array_equal(values[[0, 2]], getattr(good, key)), key
    assert t.N_impossible[1] == 0 and t.N_impossible.dtype.kind == "i"
    assert t.N_total[1] == 0 and np.array_equal(t.N_total[[0, 2]], good.N_total)
    assert t.feasible.dtype == bool and not t.feasible[1] and len(t) == 3


def test_cost_model_pickles_and_gives_the_same_costs():
    import pickle

    from metaswarm_ucav.cost import cost_model

    s = bundled_scenario("case1")
    model = cost_model(s)
    W = straight(s)[None]
    model.total(W, 0.5)
    clone = pickle.loads(pickle.dumps(model))
    assert np.array_equal(clone.total(W, 0.5), model.total(W, 0.5))


@pytest.mark.parametrize("speed", [1.0, 2.0, 0.5])
def test_zone_moving_towards_a_faster_or_slower_ucav_on_a_two_segment_path(speed):
    """The UCAV flies at ``speed``; the zone comes towards it along S–T at 0.5. They meet while
    |(speed + 0.5)·t − c0| < r, i.e. for a time 2r/(speed + 0.5) and a length speed·2r/(speed + 0.5).
    The meeting is on the second segment of S → M → T (M on the line), so the time at which that
    segment starts, L_1/speed, matters too."""
    c0, r, v = 60.0, 5.0, 0.5
    s = Scenario(**HIGH, zones=[zone_at(c0, r, velocity=(-v * U_HIGH[0], -v * U_HIGH[1]))], ucav={"speed": speed})
    W = np.array([S_HIGH, along(20.0), T_HIGH])
    expected = speed * 2 * r / (speed + v)
    assert evaluate_polylines(s, W).row()["L_inside"] == pytest.approx(expected, abs=1e-9)


def test_small_zones_still_count_danger():
    """Zones whose diameters add up to less than 1 still give c_danger = L_inside / Σ 2r."""
    s = Scenario(**HIGH, zones=[zone_at(40.0, 0.2)])
    t = evaluate_polylines(s, straight(s)).row()
    assert t["L_inside"] == pytest.approx(0.4, abs=1e-9) and t["danger"] == pytest.approx(1.0)


@pytest.mark.parametrize("offset, expected", [(5.0, 0.0), (math.sqrt(25.5), 0.0), (4.9, 6.0)])
def test_vertical_climb_next_to_a_fixed_zone(offset, expected):
    """A climb on the spot at horizontal distance ``offset`` from the center of a zone of radius 5:
    inside all along if the distance is below the radius, never if it is on the circle or beyond."""
    far = zone_at(40.0, 5.0)
    far["center"] = [far["center"][0] + offset * U_HIGH[1], far["center"][1] - offset * U_HIGH[0]]  # sideways
    s = Scenario(**HIGH, zones=[far])
    c = along(10.0)
    c[:2] = np.array(far["center"]) - offset * np.array([U_HIGH[1], -U_HIGH[0]])
    climb = CostModel(s).terms(np.array([[c, c + [0, 0, 6.0]]])).L_inside[0]  # the cost model takes any polyline
    assert climb == pytest.approx(expected, abs=1e-9)


def test_a_row_of_terms_is_plain_python_numbers_of_the_right_kind():
    from metaswarm_ucav.cost import TERM_KEYS

    s = bundled_scenario("case1")
    row = evaluate_polylines(s, np.stack([straight(s), straight(s)])).row(1)
    assert list(row) == list(TERM_KEYS)
    assert type(row["feasible"]) is bool and type(row["N_total"]) is int and type(row["N_impossible"]) is int
    assert all(type(row[k]) is float for k in ("total", "length", "L_traj", "L_under", "L_under_error"))
