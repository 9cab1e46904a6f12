"""The certified collision verdict (U12): one verdict at every sample step, never contradicted
by dense sampling; the error bound of L_under; the curvature bound of Eq. (1); edge cases."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.base.errors import ConfigError
from metaswarm_ucav.cost import RECHECK_SAMPLE_STEP, evaluate_polylines
from metaswarm_ucav.reference import path_cost
from metaswarm_ucav.scenario import Scenario, bundled_scenario
from metaswarm_ucav.terrain import SineTerrain

CASE1 = bundled_scenario("case1")
ABOVE = 8.0                                  # above Eq. (1) everywhere (|z| <= 4)
STEPS = (0.5, 0.1, RECHECK_SAMPLE_STEP)
FIXTURE = Path(__file__).parent / "data" / "reproduce_best_paths.json"


def crest_path(scenario, A, B, offset):
    """A path from S to T that flies high except for one level leg A → B at ``offset`` above the
    highest point of the terrain on A–B (below it when ``offset < 0``). Returns the polyline and
    the crest ``(u*, h*)`` (fraction along A–B, height)."""
    terrain = scenario.terrain_model
    u = np.linspace(0.0, 1.0, 4001)
    line = lambda v: terrain.height(A[0] + v * (B[0] - A[0]), A[1] + v * (B[1] - A[1]))  # noqa: E731
    i = int(np.argmax(line(u)))
    fine = np.linspace(u[max(i - 1, 0)], u[min(i + 1, u.size - 1)], 4001)   # the crest to ~1e-12
    j = int(np.argmax(line(fine)))
    u_star, h_star = float(fine[j]), float(line(fine[j:j + 1])[0])
    z = h_star + offset
    S, T = scenario.start_point, scenario.target_point
    W = np.array([S, [S[0], S[1], ABOVE], [A[0], A[1], ABOVE], [A[0], A[1], z], [B[0], B[1], z],
                  [B[0], B[1], ABOVE], [T[0], T[1], ABOVE], T])
    return W, u_star, h_star


def dense_under(scenario, W, step):
    """Plain sampling of the clearance every ``step``: the length below the terrain (midpoint
    rule) and whether any sample is below it by more than the tolerance."""
    tol = scenario.terrain.clearance_tolerance
    length, below = 0.0, False
    for A, B in zip(W[:-1], W[1:]):
        L = float(np.linalg.norm(B - A))
        n = max(1, math.ceil(L / step))
        t = (np.arange(n) + 0.5) / n
        p = A + t[:, None] * (B - A)
        g = p[:, 2] - scenario.terrain_model.height(p[:, 0], p[:, 1])
        length += L / n * np.count_nonzero(g < 0)
        below |= bool(np.any(g < -tol))
    return length, below


crest_legs = st.tuples(st.floats(5, 95), st.floats(5, 105), st.floats(0, 2 * math.pi), st.floats(4, 25))


def leg(spec):
    x, y, angle, length = spec
    A = np.array([x, y])
    return A, A + length * np.array([math.cos(angle), math.sin(angle)])


@settings(max_examples=40, deadline=None)
@given(spec=crest_legs, depth=st.floats(1e-5, 0.05), sign=st.sampled_from([-1.0, 1.0]))
def test_grazing_a_crest_gets_one_verdict_at_every_step_and_dense_sampling_agrees(spec, depth, sign):
    """A level leg ``depth`` below (or above) the crest of the terrain between A and B: the
    certified verdict is the same at steps 0.5, 0.1 and 0.01 and is the truth (infeasible iff
    below); the 0.01 re-check agrees; the L_under error bound encloses a dense measurement."""
    A, B = leg(spec)
    W, u_star, h_star = crest_path(CASE1, A, B, sign * depth)
    ends = CASE1.terrain_model.height(np.array([A[0], B[0]]), np.array([A[1], B[1]]))
    if sign < 0 and ends.max() > h_star - depth - 1e-3:
        return                                   # the leg would start or end under the terrain
    # (this path's sharp corners make it infeasible anyway: the verdict compared is the collision one)
    verdicts = [evaluate_polylines(CASE1, W, step).row() for step in STEPS]
    assert {t["L_under"] == 0 for t in verdicts} == {sign > 0}
    assert (path_cost(CASE1, W, RECHECK_SAMPLE_STEP)["L_under"] == 0) is (sign > 0)
    for t in verdicts:
        assert (t["collision"] > 0) is (sign < 0)
    fine = 2e-4
    length, below = dense_under(CASE1, W[3:5], fine)           # the crest leg; the rest flies high
    assert below is (sign < 0)
    assert not dense_under(CASE1, np.concatenate([W[:4], W[4:]]), 0.05)[1] or sign < 0
    for t in verdicts:
        assert abs(t["L_under"] - length) <= t["L_under_error"] + 2 * fine * 4 + 1e-9


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 12))
def test_random_paths_certified_verdict_matches_dense_sampling(seed, k):
    """Random polylines (many cross the terrain): the certified verdict equals dense sampling's
    whenever no dip is narrower than the dense step, and is the same at every sample step."""
    rng = np.random.default_rng(seed)
    S, T = CASE1.start_point, CASE1.target_point
    W = np.empty((6, k + 2, 3))
    W[:, 0], W[:, -1] = S, T
    W[:, 1:-1] = S + np.sort(rng.random((6, k)), axis=1)[..., None] * (T - S)
    W[:, 1:-1, :2] += rng.uniform(-25, 25, (6, k, 2))
    low = CASE1.terrain_model.height(W[:, 1:-1, 0], W[:, 1:-1, 1])
    W[:, 1:-1, 2] = low + rng.choice([-1.0, 0.0, 1.0], (6, k)) * rng.uniform(0, 1, (6, k)) ** 3
    feasible = {step: evaluate_polylines(CASE1, W, step).L_under == 0 for step in STEPS}   # the collision verdict
    assert np.array_equal(feasible[0.5], feasible[0.1]) and np.array_equal(feasible[0.5], feasible[0.01])
    for i in range(W.shape[0]):
        _, below = dense_under(CASE1, W[i], 1e-3)
        if below:                                 # a sample below: never certified clear
            assert not feasible[0.5][i]
        else:
            # clear by dense sampling: either certified clear, or a dip narrower than 1e-3 exists
            t = evaluate_polylines(CASE1, W[i], 0.5).row()
            assert t["L_under"] == 0 or t["L_under"] < 2e-3 * W.shape[1]


def test_stored_reproduce_paths_get_one_verdict_everywhere():
    """The best paths of ``metaswarm reproduce`` (tests/ucav/data): the verdict recorded by the run (the
    search), that of evaluate at 0.5, 0.1, 0.01, the figures' and the re-check all agree."""
    from metaswarm.registry import get_registry
    from metaswarm_ucav.output.report import path_record, solution_metrics

    data = json.loads(FIXTURE.read_text())
    assert len(data["paths"]) >= 6
    registry = get_registry()
    for item in data["paths"]:
        problem = registry.make_problem(item["problem"], **item["params"])
        x = np.asarray(item["x"])
        W = problem.decode(x).waypoints
        verdicts = {evaluate_polylines(problem.scenario, W, step).row()["feasible"] for step in STEPS}
        assert verdicts == {item["feasible"]}, item["label"]
        assert problem.total(x[None])[0] == pytest.approx(item["cost"], rel=1e-9), item["label"]
        metrics = solution_metrics(problem, x)
        assert metrics["feasible"] is item["feasible"] and metrics["feasible_recheck"] is item["feasible"]
        assert path_record(problem, x)["terms"]["feasible"] is item["feasible"]


# ------------------------------------------------------------------------------ curvature bound
@settings(max_examples=60, deadline=None)
@given(x=st.floats(-150, 150), y=st.floats(-150, 150), angle=st.floats(0, 2 * math.pi),
       a=st.floats(-0.5, 0.5), b=st.floats(0, 0.5))
def test_second_derivative_of_eq1_along_a_line_is_at_least_minus_H(x, y, angle, a, b):
    """``H = 1/25 + a² + b²`` (SineTerrain docstring): checked by central differences."""
    terrain = SineTerrain(a, b)
    e = np.array([math.cos(angle), math.sin(angle)])
    h = 1e-3
    t = np.array([-h, 0.0, h])
    z = terrain.height(x + t * e[0], y + t * e[1])
    second = (z[0] - 2 * z[1] + z[2]) / (h * h)
    assert second >= -terrain.curvature_bound - 1e-4
    lower, upper = terrain.segment_curvature_bounds(np.array([[x - e[0], y - e[1], 0]]),
                                                    np.array([[x + e[0], y + e[1], 0]]))
    assert lower[0] == terrain.curvature_bound and second <= upper[0] + 1e-4


@settings(max_examples=200, deadline=None)
@given(g0=st.floats(0, 1), g1=st.floats(0, 1), c=st.floats(0, 1))
def test_root_criterion_is_the_minimum_of_the_lower_bound(g0, g1, c):
    """``√g0 + √g1 >= √c`` exactly when ``(1 − t)·g0 + t·g1 − c·t(1 − t) >= 0`` on ``[0, 1]``
    (docs/ucav.md): compared with the minimum over a fine grid, away from the boundary."""
    t = np.linspace(0, 1, 20001)
    q_min = float(np.min((1 - t) * g0 + t * g1 - c * t * (1 - t)))
    certified = math.sqrt(g0) + math.sqrt(g1) >= math.sqrt(c)
    if abs(q_min) > 1e-6:
        assert certified is (q_min >= 0)


values = st.one_of(st.just(0.0), st.floats(1e-6, 1), st.floats(-1, -1e-6))    # (the grid resolves these)


@settings(max_examples=200, deadline=None)
@given(g0=values, g1=values, kappa=st.one_of(st.just(0.0), st.floats(1e-6, 2), st.floats(-2, -1e-6)))
def test_negative_fraction_of_a_quadratic(g0, g1, kappa):
    """The share of ``[0, 1]`` where ``(1 − t)·g0 + t·g1 − kappa·t(1 − t) < 0`` (the error bound
    of L_under) against a fine grid."""
    from metaswarm_ucav.terrain.certified import _negative_fraction

    t = (np.arange(200000) + 0.5) / 200000
    grid = float(np.mean((1 - t) * g0 + t * g1 - kappa * t * (1 - t) < 0))
    assert _negative_fraction(np.array([g0]), np.array([g1]), np.array([kappa]))[0] == pytest.approx(grid, abs=2e-5)


def test_negative_b_is_rejected():
    with pytest.raises(ConfigError, match="terrain.b"):
        from metaswarm_ucav.scenario import scenario_from_mapping

        scenario_from_mapping({"terrain": {"b": -0.1}})


# ------------------------------------------------------------------------------ edge cases
def test_segment_starting_on_a_zone_circle_heading_in():
    """S exactly on a zone's circle, the path heading through its center: inside 2r, finite."""
    for velocity in ((0.0, 0.0), (0.3, 0.0), (0.0, -0.2)):
        s = Scenario(start=(10, 16, 10), target=(40, 16, 10),
                     zones=({"center": (15, 16), "radius": 5, "velocity": velocity},))
        t = evaluate_polylines(s, np.array([s.start_point, s.target_point])).row()
        ref = path_cost(s, np.array([s.start_point, s.target_point]))
        assert all(math.isfinite(v) for v in t.values() if isinstance(v, float))
        assert t["L_inside"] == pytest.approx(ref["L_inside"], rel=1e-12)
        if velocity == (0.0, 0.0):
            assert t["L_inside"] == pytest.approx(10.0, rel=1e-12)
        assert t["L_inside"] > 0


@pytest.mark.parametrize("far", [1e200, -1e200, 1e101])
def test_coordinates_far_outside_the_map_are_a_clear_error(far):
    s = CASE1
    W = np.array([s.start_point, [far, 50.0, 1.0], s.target_point])
    with pytest.raises(ConfigError, match="map units from the origin"):
        evaluate_polylines(s, W)


def test_coordinates_far_but_supported_give_finite_terms():
    s = CASE1
    W = np.array([s.start_point, [1e6, 50.0, 1e5], s.target_point])
    t = evaluate_polylines(s, W, 2000.0).row()
    assert all(math.isfinite(v) for v in t.values() if isinstance(v, float))
    assert t["power"] > s.penalty and t["L_traj"] > 2e6


def test_evaluate_json_never_prints_nan(tmp_path, capsys):
    from metaswarm.cli import main

    path = tmp_path / "p.json"
    s = CASE1
    path.write_text(json.dumps({"waypoints": [s.start_point.tolist(), [1e200, 0, 0], s.target_point.tolist()]}))
    assert main(["evaluate", "--problem", "ucav-case1", "--path", str(path), "--json"]) == 2
    assert "map units from the origin" in capsys.readouterr().err
    good = {"waypoints": [s.start_point.tolist(), [30, 60, 3], s.target_point.tolist()]}
    path.write_text(json.dumps(good))
    assert main(["evaluate", "--problem", "ucav-case1", "--path", str(path), "--json"]) == 0
    out = capsys.readouterr().out
    assert "NaN" not in out and "Infinity" not in out
    terms = json.loads(out)
    assert terms["L_under_error"] >= 0 and isinstance(terms["feasible"], bool)


def test_a_vertical_segment_through_the_cone_point_has_an_exact_length_and_no_warning():
    """Along a vertical segment the terrain height is one value, so the clearance is linear and
    the length below is exact but for the fast clearance at the crossing piece's end of sure sign
    (error at most ``point_gap / (|g0| + |g1|)`` of the piece, some 1e-10). On the cone point
    ``r = 0`` the upper curvature bound is infinite; times the zero horizontal step it made NaN,
    a RuntimeWarning and an error bound of the whole segment."""
    import warnings

    from metaswarm_ucav.terrain import SineTerrain

    terrain = SineTerrain(0.2, 0.1)
    starts = np.array([[0.0, 0.0, -5.0], [3.0, 4.0, -5.0]])
    ends = np.array([[0.0, 0.0, 5.0], [3.0, 4.0, 5.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        under, error = terrain.under_length(starts, ends, 0.5, with_error=True)
    heights = terrain.height(starts[:, 0], starts[:, 1])
    assert np.allclose(under, heights + 5.0, rtol=0, atol=1e-9)
    assert np.all((error >= 0) & (error <= 1e-9)) and np.all(np.abs(under - (heights + 5.0)) <= error + 1e-12)


def test_the_upper_curvature_next_to_the_cone_point_is_infinite_without_a_warning():
    """``b/ρ`` for a line a subnormal distance from ``r = 0`` overflows to inf: the bound meant."""
    import warnings

    from metaswarm_ucav.terrain import SineTerrain

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _, upper = SineTerrain(0.2, 0.1).segment_curvature_bounds(np.array([[1e-310, 0.0, 0.0]]),
                                                                   np.array([[1e-310, 5.0, 1.0]]))
    assert np.isinf(upper).all()
