"""CMA-ES in the box: pycma's box transformation and bound penalty, updates from the unrepaired
samples, and a step-size update that stays finite whatever its input."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from metaswarm import MaxIterations, RunContext, get_registry, termination
from metaswarm_cmaes.kernels import (
    SIGMA_FLOOR, bound_penalty, bound_penalty_weights, box_transform, covariance, largest_sigma, linquad_margins,
    rank_offspring, step_size, strategy,
)

finite = st.floats(-1e6, 1e6, allow_nan=False)


@st.composite
def box_and_points(draw):
    d = draw(st.integers(1, 4))
    lower = np.array(draw(st.lists(st.floats(-1e3, 1e3), min_size=d, max_size=d)))
    width = np.array(draw(st.lists(st.floats(1e-3, 1e3), min_size=d, max_size=d)))
    scale = draw(st.sampled_from([0.1, 1.0, 10.0, 1e4]))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    X = lower + width / 2 + scale * width * rng.standard_normal((draw(st.integers(1, 20)), d))
    return X, lower, lower + width


@settings(max_examples=60, deadline=None)
@given(box_and_points())
def test_the_box_transformation_lands_in_the_box_is_the_identity_inside_and_periodic(case):
    X, lower, upper = case
    Y = box_transform(X, lower, upper)
    assert Y.shape == X.shape and np.all((Y >= lower) & (Y <= upper))
    al, au = linquad_margins(lower, upper)
    inner = (X >= lower + al) & (X <= upper - au)
    assert np.array_equal(Y[inner], X[inner])
    period = 2 * (upper - lower + al + au)
    assert np.allclose(box_transform(X + period, lower, upper), Y, atol=1e-6 * (upper - lower + np.abs(X).max()))
    # the bound itself is reached at its margin outside the box, where the map turns back
    assert np.allclose(box_transform(np.stack([lower - al, upper + au]), lower, upper), np.stack([lower, upper]))


@settings(max_examples=25, deadline=None)
@given(box_and_points())
def test_the_box_transformation_is_pycmas(case):
    cma = pytest.importorskip("cma")
    X, lower, upper = case
    reference = cma.boundary_handler.BoundTransform([list(lower), list(upper)])
    expected = np.array([reference.repair(x) for x in X])
    assert np.allclose(box_transform(X, lower, upper), expected, rtol=1e-12, atol=1e-9 * (upper - lower).max())


def test_the_bound_penalty_is_the_weighted_squared_repair_distance_and_orders_the_offspring():
    sampled = np.array([[0.0, 0.0], [1.5, 0.0], [0.0, -3.0]])
    clipped = np.clip(sampled, -1.0, 1.0)
    assert bound_penalty(clipped, sampled, np.zeros(0)).tolist() == [0.0, 0.125, 2.0]  # gamma = 1, over d = 2
    assert bound_penalty(clipped, sampled, np.array([4.0, 0.5])).tolist() == [0.0, 0.5, 1.0]
    costs = np.array([3.0, 1.0, 2.0])
    assert rank_offspring(costs).tolist() == [1, 2, 0]
    assert rank_offspring(costs, np.array([0.0, 2.5, 0.0])).tolist() == [2, 0, 1]
    assert rank_offspring(np.ones(3)).tolist() == [0, 1, 2]  # ties keep the sampling order


def test_the_penalty_weights_follow_pycma():
    """Generation by generation, the same weights as pycma's BoundPenalty on the same costs and distribution."""
    cma = pytest.importorskip("cma")
    import warnings

    d, lower, upper = 4, np.full(4, -1.0), np.full(4, 1.0)
    x_opt = np.array([1.8, -0.3, 0.2, 2.5])  # two coordinates of the optimum beyond the box
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        es = cma.CMAEvolutionStrategy(np.full(d, 0.5), 0.3, {"bounds": [-1, 1], "BoundaryHandler": cma.BoundPenalty,
                                                              "seed": 3, "verbose": -9, "popsize": 8})
        weights, history, compared = np.zeros(0), (), 0
        for _ in range(60):
            X = np.array(es.ask())
            f = ((X - x_opt) ** 2 * [1, 10, 100, 1000]).sum(axis=1)
            mean, sigma, C, generation = es.mean.copy(), es.sigma, es.C.copy(), es.countiter
            es.tell(list(X), f.tolist())
            weights, history = bound_penalty_weights(weights, history, f, mean, sigma, C, lower, upper,
                                                     generation == 1, strategy(8, d))
            gamma = es.boundary_handler.gamma
            if np.isscalar(gamma):
                assert weights.size == 0
            else:
                assert np.allclose(weights, gamma, rtol=1e-9)
                compared += 1
            assert np.allclose(history, es.boundary_handler.hist, rtol=1e-12)
    assert compared > 40  # the weights were set early and then adapted


def test_penalty_weights_of_a_mean_that_stays_out_stay_finite():
    from metaswarm_cmaes.kernels import PENALTY_WEIGHT_CEILING

    s, weights, history = strategy(6, 2), np.zeros(0), ()
    costs = np.linspace(1.0, 1e6, 6)
    with np.errstate(over="raise", invalid="raise"):
        for generation in range(30_000):  # the weight of coordinate 0 grows by exp(damp/6) a generation
            weights, history = bound_penalty_weights(weights, history, costs, np.array([1e3, 0.5]), 1e-3, np.eye(2),
                                                     np.zeros(2), np.ones(2), generation == 1, s)
        penalty = bound_penalty(np.array([[1.0, 0.5], [0.5, 0.5]]), np.array([[1e3, 0.5], [0.5, 0.5]]), weights)
    assert weights[0] == PENALTY_WEIGHT_CEILING and np.all(np.isfinite(penalty)) and penalty[1] == 0


def test_penalty_weights_without_a_spread_stay_as_they_are():
    weights, history = bound_penalty_weights(np.zeros(0), (), np.ones(6), np.full(2, 3.0), 1.0, np.eye(2),
                                             np.zeros(2), np.ones(2), False, strategy(6, 2))
    assert weights.size == 0 and history == ()  # a flat generation is no spread: nothing to scale the weights by


extreme = st.one_of(st.floats(-1e300, 1e300, allow_nan=False), st.sampled_from([np.inf, -np.inf, np.nan, 0.0, 1e-300]))


@settings(max_examples=120, deadline=None)
@given(st.lists(extreme, min_size=3, max_size=3), st.lists(extreme, min_size=3, max_size=3),
       st.one_of(st.floats(0, 1e308), st.sampled_from([np.inf, np.nan, 0.0, 5e-324])),
       st.floats(1e-300, 1e300), st.floats(0.01, 10.0))
@example([0.0, 0.0, 0.0], [0.0, 0.0, 2.0], 2.255796364348037e-213, 1.0, 0.015625)  # a tiny σ: ln σ rounds
def test_the_step_size_stays_finite_and_bounded_for_every_input(p_sigma, y_w, sigma, max_sigma, max_log_change):
    s = strategy(7, 3)
    with np.errstate(over="raise", invalid="raise", divide="raise"):  # no floating-point error either
        new_path, new_sigma = step_size(np.array(p_sigma), sigma, np.eye(3), np.ones(3), np.array(y_w), s,
                                        max_log_change=max_log_change, max_sigma=max_sigma)
    assert math.isfinite(new_sigma) and SIGMA_FLOOR <= new_sigma <= max(max_sigma, SIGMA_FLOOR)
    assert np.all(np.isfinite(new_path))
    if SIGMA_FLOOR * math.exp(max_log_change) < sigma < max_sigma * math.exp(-max_log_change):
        # exp(ln σ + change) rounds with an error of about |ln σ| ulps of the exponent
        assert abs(math.log(new_sigma / sigma)) <= max_log_change * (1 + 1e-12) + 4e-16 * abs(math.log(sigma))


def test_a_long_path_grows_sigma_by_at_most_the_limit_and_never_beyond_the_coordinate_std():
    s = strategy(10, 5)
    path, sigma = np.full(5, 1e150), 1e300
    _, grown = step_size(path, 1.0, np.eye(5), np.ones(5), np.zeros(5), s, max_log_change=1.0)
    assert grown == pytest.approx(math.e)  # without the limit: exp(c_s/d_s (||p||/chi_n - 1)) overflows
    _, capped = step_size(path, sigma, np.eye(5), np.ones(5), np.zeros(5), s, max_sigma=largest_sigma(
        np.diag([1.0, 4.0, 1.0, 1.0, 1.0]), np.full(5, 10.0), 1 / 3))
    assert capped == pytest.approx(10 / 3 / 2)  # the widest coordinate's std at a third of the width
    _, shrunk = step_size(np.zeros(5), SIGMA_FLOOR, np.eye(5), np.ones(5), np.zeros(5), s)
    assert shrunk == SIGMA_FLOOR


def test_a_covariance_update_that_is_not_finite_is_skipped():
    s = strategy(6, 2)
    C, B, D, p_c = np.eye(2), np.eye(2), np.ones(2), np.zeros(2)
    y = np.array([[np.inf, 0.0]] + [[1.0, 0.0]] * 5)
    out = covariance(C, B, D, p_c, np.zeros(2), y, np.array([np.inf, 0.0]), 1, s)
    assert all(a is b for a, b in zip(out, (C, B, D, p_c)))


@pytest.mark.parametrize("boundary", ["transform", "reflect", "clip", "penalty"])
def test_the_overflowing_run_of_issue_25_ends_normally(boundary, capsys):
    """f10 without restarts drove the old step-size update to exp overflow within 5000 FEs."""
    from metaswarm.cli import main

    code = main(["run", "--problem", "bbob", "--problem-set", "function=10", "--problem-set", "instance=7",
                 "--problem-set", "dim=5", "--algorithm", "cmaes", "--set", "restarts=none", "--set",
                 f"boundary={boundary}", "--evaluations", "5000", "--seed", "7005"])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert "5000 evaluations" in out.out and "Traceback" not in out.err


@pytest.mark.parametrize("boundary", ["transform", "penalty"])
@pytest.mark.parametrize("d", [2, 5, 10])
def test_the_linear_slope_is_solved_in_the_box(registry, boundary, d):
    """f5's optimum is a corner of the box: both of pycma's handlings reach it in every instance
    (the core's reflection solved none at d = 5 and 10)."""
    for instance in (1, 2, 3):
        p = registry.make_problem("bbob", function=5, instance=instance, dim=d)
        target = p.optimum_cost + 1e-8
        r = registry.make_algorithm("cmaes", boundary=boundary).run(p, termination(evaluations=2000 * d, target=target),
                                                                    seed=instance)
        assert r.best_cost <= target, (instance, r.best_cost - p.optimum_cost)


def test_the_update_learns_from_the_samples_and_the_penalty_from_the_repair(registry):
    """With pycma's handlings, the new mean is the weighted mean of the best μ offspring as they
    were sampled, ranked by the cost where they were evaluated (plus, with the penalty, the
    weighted squared distance of their repair)."""
    from metaswarm.testing import ShiftedSphere
    from metaswarm_cmaes import CmaBoundPenalty, CmaMean

    edge = ShiftedSphere(3, shift=5.0)  # the optimum a corner of the box: many samples leave it
    for boundary in ("transform", "penalty"):
        opt = registry.make_algorithm("cmaes", boundary=boundary, restarts="none")
        opt.run(edge, MaxIterations(20), seed=5)
        state = opt.state.copy()
        moved = np.any(state.X != state.cma_offspring, axis=1)
        assert moved.any() and np.all((state.X >= edge.lower) & (state.X <= edge.upper))
        ctx = RunContext(edge.lower, edge.upper, np.random.default_rng(0), planned_iterations=20)
        penalty = None
        if boundary == "penalty":
            assert np.array_equal(state.X, np.clip(state.cma_offspring, edge.lower, edge.upper))
            out = CmaBoundPenalty().step(state, ctx)
            penalty = out["cma_penalty"]
            assert np.all(penalty[~moved] == 0) and np.all(penalty[moved] > 0)
            state.update(out)
        order = rank_offspring(state.costs, penalty)
        s = strategy(state.X.shape[0], 3)
        expected = s.weights[: s.mu] @ state.cma_offspring[order[: s.mu]]
        new = CmaMean(learn_from="samples").step(state, ctx)
        assert np.allclose(new["cma_mean"], expected)
        assert np.allclose(new["cma_y"], (state.cma_offspring[order] - state.cma_mean) / state.cma_sigma)
        built = next(o for o in opt.schedule.operators if isinstance(o, CmaMean))
        assert built.params.learn_from == "samples"
