"""Hypothesis properties of the PIO, PPPIO, PSO and DE operators and algorithms."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import FunctionProblem, MaxIterations, get_registry
from metaswarm.testing.strategies import boxes, swarm_states
from metaswarm_de import DeSelection
from metaswarm_pio import LandmarkHalving, ParallelLandmark
from metaswarm_pio.kernels import halved, landmark_count, weighted_center
from metaswarm_predator_prey import predator_prey
from metaswarm_pso import PsoUpdate

ALGORITHMS = ["pio", "pppio", "pso", "pp-pso", "de"]
BOUNDARIES = ["clip", "reflect", "random_reinit"]
SETTINGS = settings(max_examples=40)


def _distances(X, x_c):
    return np.linalg.norm(X - x_c, axis=1)


@SETTINGS
@given(swarm_states(max_size=30))
def test_landmark_halving_never_moves_a_pigeon_farther_from_the_centre(sc):
    state, ctx = sc
    keep = np.argsort(state.costs, kind="stable")[: halved(state.X.shape[0])]
    before = state.X[keep]
    x_c = weighted_center(before, state.costs[keep])
    after = LandmarkHalving().step(state, ctx)["X"]
    old, new = _distances(before, x_c), _distances(after, x_c)
    assert np.all(new <= old * (1 + 1e-12) + 1e-12 * np.linalg.norm(ctx.span))


@SETTINGS
@given(swarm_states(max_size=30), st.floats(0.01, 0.99), st.floats(0.01, 0.99))
def test_parallel_landmark_never_moves_a_pigeon_farther_from_the_centre(sc, c, s):
    state, ctx = sc
    best = np.argsort(state.costs)[: landmark_count(c, state.X.shape[0])]
    x_c = weighted_center(state.X[best], state.costs[best])
    after = ParallelLandmark(c=c, s=s).step(state, ctx)["X"]
    old, new = _distances(state.X, x_c), _distances(after, x_c)
    assert np.all(new <= old * (1 + 1e-12) + 1e-12 * np.linalg.norm(ctx.span))


@settings(max_examples=25)
@given(st.integers(2, 200), st.integers(2, 40))
def test_basic_pio_halves_its_population_in_the_landmark_phase(np_, iterations):
    problem = FunctionProblem(lambda X: np.einsum("ij,ij->i", X, X), [-1.0] * 2, [1.0] * 2)
    r = get_registry().make_algorithm("pio", population_size=np_).run(problem, MaxIterations(iterations), seed=0)
    sizes = np.diff(r.history_evaluations).tolist()  # one evaluation of the population per iteration
    nc1 = max(1, round(0.75 * iterations))  # A18
    expected, n = [np_] * min(nc1, iterations), np_
    for _ in range(iterations - len(expected)):
        n = max(1, math.ceil(n / 2))
        expected.append(n)
    assert sizes == expected
    assert r.evaluations == np_ + sum(expected)


@SETTINGS
@given(
    st.integers(2, 25), st.integers(1, 6), st.integers(0, 2**32 - 1),
    st.floats(1e-3, 1.0), st.floats(0.0, 1.0), st.booleans(),
)
def test_predator_prey_moves_every_prey_away_from_the_predator_in_every_dimension(n, d, seed, rho, tau, replace):
    rng = np.random.default_rng(seed)
    span = 10.0 ** rng.uniform(-2, 2, d)
    X = rng.random((n, d)) * span
    costs = rng.random(n)
    u = 2 * rng.random(d) - 1
    out = predator_prey(X, costs, span, u, rho, rho, offset_decay=1 - tau, worst_becomes_predator=replace)
    worst = int(costs.argmax())
    p = X[worst] + (1 - tau) * rho * span * u
    prey = np.arange(n) != worst
    before, after = X[prey] - p, out[prey] - p
    assert np.all(np.sign(after) == np.sign(before))
    assert np.all(np.abs(after) > np.abs(before))
    assert np.allclose(out[worst], p if replace else X[worst], rtol=1e-12, atol=0)


@SETTINGS
@given(st.integers(2, 25), st.integers(1, 6), st.integers(0, 2**32 - 1), st.floats(1e-3, 1.0), st.floats(0.0, 1.0))
def test_euclidean_predator_prey_moves_every_prey_farther_along_its_own_direction(n, d, seed, rho, tau):
    rng = np.random.default_rng(seed)
    span = 10.0 ** rng.uniform(-2, 2, d)
    X = rng.random((n, d)) * span
    costs = rng.random(n)
    u = 2 * rng.random(d) - 1
    out = predator_prey(X, costs, span, u, rho, rho, offset_decay=1 - tau, euclidean=True)
    worst = int(costs.argmax())
    p = X[worst] + (1 - tau) * rho * span * u
    prey = np.arange(n) != worst
    before, after = (X[prey] - p) / span, (out[prey] - p) / span
    dist_before, dist_after = np.linalg.norm(before, axis=1), np.linalg.norm(after, axis=1)
    moved = dist_before > 0
    # pushed straight away: the normalised offset grows by rho*e^(-distance) along the same direction
    assert np.allclose(dist_after[moved], dist_before[moved] + rho * np.exp(-dist_before[moved]), rtol=1e-9)
    assert np.allclose(after[moved] / dist_after[moved, None], before[moved] / dist_before[moved, None], atol=1e-9)


@SETTINGS
@given(swarm_states(max_size=30), st.floats(0, 0.99), st.floats(0, 3), st.floats(0, 3), st.floats(0.01, 1.0))
def test_pso_velocity_clamp_holds(sc, w, c1, c2, vmax):
    state, ctx = sc
    state.update({"pbest_X": ctx.lower + ctx.rng.random(state.X.shape) * ctx.span, "V": state.V * 50})
    out = PsoUpdate(w=w, c1=c1, c2=c2, vmax=vmax).step(state, ctx)
    assert np.all(np.abs(out["V"]) <= vmax * ctx.span)
    assert np.array_equal(out["X"], state.X + out["V"])


@SETTINGS
@given(swarm_states(min_size=4, max_size=30), st.integers(0, 2**32 - 1))
def test_de_selection_never_worsens_an_individual(sc, seed):
    state, ctx = sc
    rng = np.random.default_rng(seed)
    trials = ctx.lower + rng.random(state.X.shape) * ctx.span
    trial_costs = np.where(rng.random(len(trials)) < 0.2, np.inf, rng.random(len(trials)) * 2)
    parent_costs = np.where(rng.random(len(trials)) < 0.2, np.inf, rng.random(len(trials)) * 2)
    state.update({"parent_X": state.X, "parent_cost": parent_costs, "X": trials, "costs": trial_costs})
    out = DeSelection().step(state, ctx)
    assert np.all(out["costs"] <= parent_costs)
    from_trial = np.all(out["X"] == trials, axis=1) & (out["costs"] == trial_costs)
    from_parent = np.all(out["X"] == state.parent_X, axis=1) & (out["costs"] == parent_costs)
    assert np.all(from_trial | from_parent)


@settings(max_examples=30)
@given(st.sampled_from(ALGORITHMS), st.sampled_from(BOUNDARIES), boxes(max_dim=5), st.integers(4, 12), st.integers(0, 2**32 - 1))
def test_every_algorithm_stays_in_bounds_and_is_deterministic(name, boundary, box, np_, seed):
    lower, upper = box
    centre = lower + 0.8 * (upper - lower)  # optimum near a face: moves often leave the box
    problem = FunctionProblem(lambda X: np.sum(((X - centre) / (upper - lower)) ** 2, axis=1), lower, upper)
    outside = []

    def check(state, ctx):
        outside.append(bool(np.any(state.X < lower) or np.any(state.X > upper)))
        assert state.X.shape[1] == lower.shape[0] and state.costs.shape == (state.X.shape[0],)

    make = lambda: get_registry().make_algorithm(name, population_size=np_, boundary=boundary)  # noqa: E731
    a = make().run(problem, MaxIterations(12), seed=seed, callbacks=[check])
    b = make().run(problem, MaxIterations(12), seed=seed)
    assert not any(outside)
    assert np.all((a.best_x >= lower) & (a.best_x <= upper))
    assert a == b
