"""The SPSO benchmark problem (their cost J1–J4, both vectors, S1–S3) and the SPSO operators."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.base.errors import ConfigError
from metaswarm.experiments.spec import load_experiment
from metaswarm.registry import get_registry
from metaswarm.core.state import RunContext, SwarmState
from metaswarm_pso.spso import RedrawIfNoneFinite, SpsoUpdate, mirror_velocity_kernel
from metaswarm_spso import SpsoProblem, SpsoScenario
from metaswarm_spso.report import solution_metrics


@pytest.fixture(scope="module")
def flat(tmp_path_factory):
    """A flat 100 × 100 map at height 10 with one threat, their other settings."""
    path = tmp_path_factory.mktemp("spso") / "flat.npy"
    np.save(path, np.full((100, 100), 10.0))
    return SpsoScenario(terrain=path, threats=((50.0, 50.0, 5.0),), start=(10.0, 10.0, 150.0),
                        end=(90.0, 10.0, 150.0), nodes=3)


def cartesian(problem, nodes):
    """Decision vector of interior nodes ``(n, 3)`` in the Cartesian layout."""
    return np.asarray(nodes, dtype=float).T.ravel()


def test_a_straight_level_path_costs_five_times_its_length(flat):
    p = SpsoProblem(flat, representation="cartesian")
    x = cartesian(p, [[30, 10, 150], [50, 10, 150], [70, 10, 150]])
    t = p.terms(x)
    assert t["J1"][0] == pytest.approx(80.0)
    assert t["J2"][0] == 0.0 and t["J4"][0] == 0.0
    assert t["J3"][0] == 0.0                                   # every node in the middle of the band
    assert p.evaluate(x[None])[0] == pytest.approx(5 * 80.0)


def test_threat_bands_and_collisions_are_theirs(flat):
    p = SpsoProblem(flat, representation="cartesian")
    # two segments at distance d from the threat centre (R = 5, size 1, danger 10): R + 11 − d each
    for d, j2 in ((20.0, 0.0), (10.0, 12.0), (5.5, math.inf)):
        y = 50.0 - d
        x = cartesian(p, [[30, y, 150], [50, y, 150], [70, y, 150]])
        assert p.terms(x)["J2"][0] == pytest.approx(j2)
    assert p.evaluate(cartesian(p, [[30, 45.5, 150], [50, 45.5, 150], [70, 45.5, 150]])[None])[0] == math.inf


def test_altitude_and_smoothness_terms(flat):
    p = SpsoProblem(flat, representation="cartesian")
    x = cartesian(p, [[30, 10, 120], [50, 10, 150], [70, 10, 200]])
    assert p.terms(x)["J3"][0] == pytest.approx(10 * 0 + 30 + 0 + 50)
    turns = p.terms(cartesian(p, [[30, 10, 150], [30, 40, 150], [60, 40, 150]]))["J4"][0]
    # S→(30,10): along x; (30,10)→(30,40): +90°; (30,40)→(60,40): −90°; (60,40)→T (90,10): 45° exactly, not counted
    assert turns == pytest.approx(180.0)


def test_zero_length_projections_are_skipped_like_their_code(flat):
    p = SpsoProblem(flat, representation="cartesian")
    # node 2 straight above node 1: the climb is vertical (90°) and the turn is measured between
    # the segments before and after it
    x = cartesian(p, [[30, 10, 150], [30, 10, 190], [70, 10, 150]])
    t = p.terms(x)
    assert np.isfinite(t["J4"][0])
    assert t["J4"][0] > 90.0                                    # climb-angle changes above 45° count


def test_spherical_decoding_follows_their_formula_and_clips(flat):
    p = SpsoProblem(flat, representation="spherical")
    n = flat.nodes
    r, psi, phi = np.full(n, 20.0), np.zeros(n), np.full(n, math.pi / 2)   # sinφ = 1: along +x
    W = p.decode(np.concatenate([r, psi, phi]))
    np.testing.assert_allclose(W[1:-1, 0], [30.0, 50.0, 70.0])
    np.testing.assert_allclose(W[1:-1, 1], 10.0, atol=1e-9)
    # climbing steeply leaves the band: z is clipped to z_max after every step
    W = p.decode(np.concatenate([r, np.full(n, math.pi / 4), phi]))
    assert W[1, 2] == pytest.approx(150 + 20 * math.sin(math.pi / 4))
    assert np.all(W[1:-1, 2] <= 200.0)
    assert W[-1].tolist() == [90.0, 10.0, 150.0]


def test_heading_reading_s3():
    theirs = SpsoProblem(representation="spherical", heading="theirs")
    target = SpsoProblem(representation="spherical", heading="target")
    n = theirs.scenario.nodes
    for p in (theirs, target):
        mid = 0.5 * (p.lower + p.upper)
        W = p.decode(mid)
        direction = math.degrees(math.atan2(W[n, 1] - W[0, 1], W[n, 0] - W[0, 0]))
        # decoded paths head towards T (at 49.4° from S): within the φ range of ±45°
        assert abs(direction - 49.4) < 45
    assert theirs.phi0 == pytest.approx(math.atan2(700, 600))
    assert target.phi0 == pytest.approx(math.atan2(600, 700))


def test_nearest_reading_uses_their_rounding():
    bil = SpsoProblem(representation="cartesian", interpolation="bilinear")
    near = SpsoProblem(representation="cartesian", interpolation="nearest")
    H = near.cost.grid.heights
    x, y = 300.4, 250.6
    assert near.cost.grid.height(x, y) == H[round(y) - 1, round(x) - 1]
    assert bil.cost.grid.height(300.0, 250.0) == H[249, 299]


def test_segments_that_cut_the_terrain_are_reported_and_optionally_infinite(tmp_path):
    H = np.full((100, 100), 10.0)
    H[:, 48:52] = 300.0                                     # a wall across the map
    np.save(tmp_path / "wall.npy", H)
    s = SpsoScenario(terrain=tmp_path / "wall.npy", threats=(), start=(10.0, 10.0, 150.0), end=(90.0, 10.0, 150.0), nodes=2)
    x = np.array([[30.0, 70.0], [10.0, 10.0], [150.0, 150.0]]).ravel()   # nodes at x = 30 and 70: the wall between
    off = SpsoProblem(s, representation="cartesian")
    on = SpsoProblem(s, representation="cartesian", terrain_check=True)
    m = solution_metrics(off, x)
    assert m["finite"] and m["cuts_terrain"] and not m["feasible"] and m["L_under"] > 0
    assert not m["feasible_recheck"]                          # plain sampling sees the wall too
    assert np.isfinite(off.evaluate(x[None])[0]) and on.evaluate(x[None])[0] == math.inf


def test_metrics_of_a_run_without_any_finite_cost():
    p = SpsoProblem(representation="cartesian")
    m = solution_metrics(p, np.full(p.dimension, np.nan))
    assert not m["feasible"] and not m["finite"] and not m["feasible_recheck"]


def test_the_exact_terrain_check_and_plain_sampling_agree_on_random_paths():
    from metaswarm_spso.report import sampled_cut

    # their map, but nodes only 0-20 above the ground, so that segments do cut the terrain
    p = SpsoProblem(SpsoScenario(z_band=(0.0, 20.0), start=(200.0, 100.0, 10.0), end=(800.0, 800.0, 10.0)),
                    representation="cartesian")
    X = p.lower + np.random.default_rng(4).random((60, p.dimension)) * (p.upper - p.lower)
    t = p.terms(X)
    sampled = np.array([sampled_cut(p, W) for W in p.polylines(X)])
    assert sampled.sum() >= 5                                 # long random segments do cut the terrain
    assert np.all(t["cuts_terrain"][sampled])                 # what sampling sees, the exact check sees
    assert np.all(sampled[t["L_under"] > 1.0])                # and every cut longer than 1 unit is sampled


def test_bad_scenarios_are_clear_errors(flat):
    with pytest.raises(ConfigError, match="outside the map"):
        SpsoProblem(flat.model_copy(update={"start": (500.0, 10.0, 150.0)}))
    with pytest.raises(ConfigError, match="representation"):
        get_registry().make_problem("spso", representation="polar")


# ------------------------------------------------------------------------------ operators
def _state(X, V, costs=None):
    costs = np.zeros(X.shape[0]) if costs is None else costs
    return SwarmState(X=X, costs=costs, best_x=X[0].copy(), best_cost=0.0, iteration=3, evaluations=0,
                      V=V, pbest_X=X.copy(), pbest_cost=costs.copy())


@settings(max_examples=30)
@given(n=st.integers(1, 6), d=st.integers(1, 5), seed=st.integers(0, 2**32 - 1))
def test_mirroring_reverses_exactly_the_components_that_left_and_clips_them(n, d, seed):
    rng = np.random.default_rng(seed)
    lower, upper = -np.ones(d), np.ones(d)
    X = rng.uniform(-2, 2, (n, d))
    V = rng.normal(size=(n, d))
    Xn, Vn = mirror_velocity_kernel(X, V, lower, upper)
    out = (X < lower) | (X > upper)
    np.testing.assert_array_equal(Vn[out], -V[out])
    np.testing.assert_array_equal(Vn[~out], V[~out])
    assert np.all((Xn >= lower) & (Xn <= upper))
    np.testing.assert_array_equal(Xn[~out], X[~out])


def test_spso_inertia_is_damped_geometrically():
    ctx = RunContext.for_bounds(np.zeros(2), np.ones(2), seed=0)
    X = np.full((1, 2), 0.5)
    V = np.full((1, 2), 0.1)
    op = SpsoUpdate(w=1.0, w_damp=0.5, c1=0.0, c2=0.0)
    st3 = _state(X, V)                                          # iteration 3: w = 1·0.5² = 0.25
    np.testing.assert_allclose(op.step(st3, ctx)["V"], 0.025)


def test_redraw_only_when_no_cost_is_finite():
    ctx = RunContext.for_bounds(np.zeros(3), np.ones(3), seed=0)
    X = np.full((4, 3), 0.5)
    keep = RedrawIfNoneFinite().step(_state(X, X, np.array([np.inf, 1.0, np.inf, np.inf])), ctx)
    np.testing.assert_array_equal(keep["X"], X)
    new = RedrawIfNoneFinite().step(_state(X, X, np.full(4, np.inf)), ctx)
    assert not np.allclose(new["X"], X) and np.all(new["V"] == 0)


def test_spso_initialisation_finds_a_finite_cost_on_their_scenario():
    p = get_registry().make_problem("spso")
    opt = get_registry().make_algorithm("spso", population_size=60, planned_iterations=2, init_rounds=6)
    r = opt.run(p, seed=5)
    assert math.isfinite(r.best_cost)
    assert r.evaluations == 60 * (1 + 6) + 60 * 2                 # every redraw round is counted


def test_the_bundled_experiment_parses_and_states_the_claim():
    entry = get_registry().experiment("spso")
    spec = load_experiment(entry.path)
    section = spec.sections[0]
    assert section.claim.best == "SPSO" and section.claim.problem == "spherical"
    assert {a.label for a in section.algorithms} >= {"SPSO", "PSO", "DE", "PPPIO"}


def test_the_report_hook_writes_paths_and_both_figures(tmp_path):
    from metaswarm_spso.report import write_report

    p = SpsoProblem(representation="spherical")
    rng = np.random.default_rng(0)
    sols = {"a": p.lower + rng.random(p.dimension) * (p.upper - p.lower), "b": 0.5 * (p.lower + p.upper)}
    written = write_report(p, sols, tmp_path)
    assert {w.name for w in written} == {"path-a.json", "path-b.json", "plan.png", "plan3d.png"}
    import json

    record = json.loads((tmp_path / "path-b.json").read_text())
    assert record["terms"]["feasible"] in (True, False) and len(record["nodes_absolute"]) == p.scenario.nodes + 2


def test_the_redraw_replaces_a_wholly_infinite_population_with_resting_pigeons():
    from metaswarm.testing import example_state
    from metaswarm_pso.spso import RedrawIfNoneFinite

    op = RedrawIfNoneFinite()
    state, ctx = example_state(op, n=7, d=3, seed=2)
    kept = op.step(state, ctx)
    assert set(kept) == {"X"} and kept["X"] is state.X
    state.update({"costs": np.full(7, np.inf)})
    out = op.step(state, ctx)
    assert out["V"].shape == state.X.shape and not out["V"].any()
    assert out["X"].shape == (7, 3) and np.all((out["X"] >= ctx.lower) & (out["X"] <= ctx.upper))
    assert not np.array_equal(out["X"], state.X)
