"""The engine: FE accounting, best-so-far, NaN handling, terminations, schedules, ask/tell."""

import math
import pickle

import numpy as np
import pytest

from metaswarm import (
    EVALUATE, ConfigError, FunctionProblem, MaxEvaluations, MaxIterations, Operator, Optimizer, Phase,
    Pipeline, Schedule, Stagnation, TargetCost, UniformInit, WallTime, termination,
)
from metaswarm.blocks.boundary import Clip, reflect_kernel
from metaswarm.testing import ShiftedSphere


class Jitter(Operator):
    name = "test_jitter"

    def step(self, state, ctx):
        return {"X": state.X + 0.1 * ctx.rng.standard_normal(state.X.shape)}


class RecordT(Operator):
    """Moves nothing; records t and Nc it saw (for schedule tests)."""

    name = "test_record"
    seen: list = []

    def step(self, state, ctx):
        RecordT.seen.append((state.iteration, ctx.planned_iterations, state.X.shape[0]))
        return {}


def sphere_problem(d=3):
    return FunctionProblem(lambda X: np.sum(X * X, axis=1), [-5] * d, [5] * d, name="sphere3")


def make(n=10, steps=None):
    return Optimizer(Pipeline(*(steps or (Jitter(), Clip(), EVALUATE))), population_size=n)


@pytest.mark.parametrize("budget", [1, 9, 10, 11, 57, 100])
def test_fe_budget_exact_and_never_exceeded(budget):
    r = make(10).run(sphere_problem(), MaxEvaluations(budget), seed=1)
    assert r.evaluations == budget
    assert r.stop_reason == "max_evaluations"
    assert r.history_evaluations[-1] == budget


def test_iteration_accounting_two_evaluations_per_iteration():
    opt = Optimizer(Pipeline(Jitter(), Clip(), EVALUATE, Jitter(), Clip(), EVALUATE), population_size=20)
    r = opt.run(sphere_problem(), MaxIterations(10), seed=0)
    assert r.evaluations == 20 + 2 * 20 * 10
    assert r.iterations == 10
    assert list(r.history_iterations) == list(range(11))
    assert list(r.history_evaluations) == [20 + 40 * i for i in range(11)]


def test_best_so_far_is_elitist_and_matches_best_x():
    p = sphere_problem()
    r = make(8).run(p, MaxIterations(30), seed=4)
    assert np.all(np.diff(r.history_best) <= 0)
    assert r.best_cost == pytest.approx(float(p.evaluate(r.best_x[None])[0]), abs=0)


def test_nan_and_inf_costs_are_worst_and_counted():
    calls = {"n": 0}

    def f(X):
        out = np.sum(X * X, axis=1)
        calls["n"] += 1
        out[::3] = np.nan
        out[1::3] = np.inf if calls["n"] % 2 else -np.inf
        return out

    p = FunctionProblem(f, [-1] * 2, [1] * 2)
    r = make(6).run(p, MaxIterations(3), seed=0)
    assert r.invalid_evaluations == 4 * (2 + 2)  # rows 0,3 NaN and rows 1,4 ±inf, per batch of 6
    assert math.isfinite(r.best_cost)
    assert np.isfinite(r.history_best[0])


def test_all_invalid_gives_inf_best_and_nan_x():
    p = FunctionProblem(lambda X: np.full(len(X), np.nan), [-1], [1])
    r = make(4).run(p, MaxIterations(2), seed=0)
    assert r.best_cost == math.inf and np.all(np.isnan(r.best_x))
    assert r.invalid_evaluations == 12


def test_ask_tell_equals_run_and_truncated_last_batch():
    p = sphere_problem()
    ref = make(10).run(p, MaxEvaluations(35), seed=9)
    opt = make(10).start(p, MaxEvaluations(35), seed=9)
    sizes = []
    while not opt.done:
        X = opt.ask()
        sizes.append(len(X))
        opt.tell(p.evaluate(X))
    assert sizes == [10, 10, 10, 5]
    got = opt.result()
    assert got.best_cost == ref.best_cost and np.array_equal(got.best_x, ref.best_x)
    assert np.array_equal(got.history_best, ref.history_best)


def test_same_seed_same_result_different_seed_different():
    p = sphere_problem()
    a = make().run(p, MaxIterations(5), seed=3)
    b = make().run(p, MaxIterations(5), seed=3)
    c = make().run(p, MaxIterations(5), seed=4)
    assert a == b
    assert not np.array_equal(a.best_x, c.best_x)


def test_seed_none_is_drawn_and_reported_and_reproduces():
    p = sphere_problem()
    a = make().run(p, MaxIterations(3))
    assert isinstance(a.seed, int)
    assert make().run(p, MaxIterations(3), seed=a.seed).best_cost == a.best_cost


def test_target_stagnation_walltime_callback():
    p = sphere_problem()
    r = make().run(p, TargetCost(5.0) | MaxIterations(10_000), seed=0)
    assert r.stop_reason == "target_cost" and r.best_cost <= 5.0
    frozen = Optimizer(Pipeline(EVALUATE), population_size=5)  # never moves: stagnates at once
    r = frozen.run(p, Stagnation(4) | MaxIterations(100), seed=0)
    assert r.stop_reason == "stagnation" and r.iterations == 4
    r = make().run(p, WallTime(0.05), seed=0)
    assert r.stop_reason == "wall_time" and r.elapsed_s >= 0.05
    r = make().run(p, MaxIterations(50), seed=0, callbacks=[lambda s, c: s.iteration >= 7])
    assert r.stop_reason == "callback" and r.iterations == 7


def test_termination_builder_and_errors():
    t = termination(iterations=5, evaluations=100)
    assert [c.reason for c in t.criteria] == ["max_iterations", "max_evaluations"]
    with pytest.raises(ConfigError, match="no termination"):
        termination()
    with pytest.raises(ConfigError, match="iterations = 0"):
        MaxIterations(0)
    with pytest.raises(ConfigError, match="target"):
        TargetCost(float("nan"))


def test_schedule_phases_follow_planned_iterations_a17_a18():
    RecordT.seen = []
    sched = Schedule([Phase(Pipeline(RecordT(), Jitter(), EVALUATE), share=0.75), Phase(Pipeline(Jitter(), EVALUATE))])
    opt = Optimizer(sched, population_size=4)
    opt.run(sphere_problem(), MaxIterations(200), seed=0)
    assert [t for t, _, _ in RecordT.seen] == list(range(1, 151))
    assert {nc for _, nc, _ in RecordT.seen} == {200}
    # under an FE budget Nc = budget / FEs per iteration of the first phase
    RecordT.seen = []
    opt.run(sphere_problem(), MaxEvaluations(400), seed=0)
    assert {nc for _, nc, _ in RecordT.seen} == {100}
    assert max(t for t, _, _ in RecordT.seen) == 75
    # otherwise the configured planned_iterations
    RecordT.seen = []
    Optimizer(sched, population_size=4, planned_iterations=40).run(sphere_problem(), TargetCost(-1) | WallTime(0.5), seed=0)
    assert {nc for _, nc, _ in RecordT.seen} == {40}
    assert max(t for t, _, _ in RecordT.seen) == 30


def test_run_context_progress_is_capped():
    from metaswarm import RunContext

    ctx = RunContext.for_bounds([0], [1], planned_iterations=10)
    assert ctx.progress(5) == 0.5 and ctx.progress(15) == 1.0


def test_schedule_with_a_fixed_end_stops_there_and_leaves_fes_unspent():
    sched = Schedule([Phase(Pipeline(Jitter(), EVALUATE), share=0.5), Phase(Pipeline(Jitter(), EVALUATE), share=0.25)])
    r = Optimizer(sched, population_size=4).run(sphere_problem(), MaxEvaluations(400), seed=0)
    assert r.stop_reason == "schedule_complete"
    assert r.iterations == 75 and r.evaluations == 4 + 75 * 4


def test_callbacks_see_the_last_iteration():
    seen = []
    make().run(sphere_problem(), MaxIterations(3), seed=0, callbacks=[lambda s, c: seen.append(s.iteration)])
    assert seen == [1, 2, 3]


def test_fixed_length_phases_and_invalid_phases():
    s = Schedule([Phase(Pipeline(EVALUATE), iterations=3), Phase(Pipeline(EVALUATE), share=0.5), Phase(Pipeline(EVALUATE))])
    assert s.phase_ends(10) == [3, 8]
    with pytest.raises(ConfigError):
        Phase(Pipeline(), share=1.5)
    with pytest.raises(ConfigError, match="last phase"):
        Schedule([Phase(Pipeline(EVALUATE)), Phase(Pipeline(EVALUATE))]).phase_ends(10)


def test_pipeline_checks_required_fields():
    class NeedsP(Operator):
        name = "needs_p"
        requires = ("pbest_X",)

        def step(self, state, ctx):
            return {"X": state.pbest_X}

    class MakesP(Operator):
        name = "makes_p"
        provides = ("pbest_X",)
        setup_provides = ("pbest_X",)

        def setup(self, state, ctx):
            return {"pbest_X": state.X.copy()}

        def step(self, state, ctx):
            return {}

    with pytest.raises(ConfigError, match="pbest_X"):
        Optimizer(Pipeline(NeedsP(), EVALUATE))
    r = Optimizer(Pipeline(MakesP(), NeedsP(), EVALUATE), population_size=3).run(sphere_problem(), MaxIterations(2), seed=0)
    assert r.evaluations == 9


def test_init_must_evaluate_and_bad_arguments():
    with pytest.raises(ConfigError, match="EVALUATE"):
        Optimizer(Pipeline(EVALUATE), init=Pipeline(UniformInit()))
    with pytest.raises(ConfigError, match="planned_iterations"):
        Optimizer(Pipeline(EVALUATE), planned_iterations=0)
    with pytest.raises(ConfigError, match="seed"):
        make().run(sphere_problem(), MaxIterations(1), seed=-1)
    with pytest.raises(TypeError):
        Pipeline("evaluate")


def test_optimizer_pickles_and_runs_after_unpickling():
    opt = make()
    opt.run(sphere_problem(), MaxIterations(2), seed=0)
    clone = pickle.loads(pickle.dumps(opt))
    assert clone.run(sphere_problem(), MaxIterations(2), seed=0) == opt.run(sphere_problem(), MaxIterations(2), seed=0)


def test_result_json_round_trip(tmp_path):
    r = make().run(ShiftedSphere(3), MaxIterations(4), seed=1)
    back = type(r).from_json(r.to_json())
    assert back == r
    r.save(tmp_path / "r.json")
    assert type(r).from_json((tmp_path / "r.json").read_text()) == r


def test_reflect_kernel_lands_inside_and_is_identity_inside():
    lo, hi = np.array([0.0, -1.0]), np.array([1.0, 1.0])
    X = np.array([[0.5, 0.0], [1.25, -1.5], [-0.25, 3.5], [7.3, -9.9]])
    Y = reflect_kernel(X, lo, hi)
    assert np.all((Y >= lo) & (Y <= hi))
    assert np.allclose(Y[0], X[0]) and np.allclose(Y[1], [0.75, -0.5]) and np.allclose(Y[2], [0.25, -0.5])


class Descent(Operator):
    """Moves every point a tenth of the way to the origin: the best-so-far improves at every iteration."""

    name = "test_descent"

    def step(self, state, ctx):
        return {"X": 0.9 * state.X}


@pytest.mark.parametrize("patience", [1, 3])
def test_stagnation_never_stops_a_run_that_keeps_improving(patience):
    r = Optimizer(Pipeline(Descent(), EVALUATE), population_size=4).run(
        sphere_problem(), Stagnation(patience) | MaxIterations(30), seed=0
    )
    assert np.all(np.diff(r.history_best) < 0)
    assert r.stop_reason == "max_iterations" and r.iterations == 30


def test_stagnation_counts_from_the_last_improvement():
    """Improves for 5 iterations, then stands still: Stagnation(3) stops at iteration 5 + 3."""

    class DescentThenStop(Operator):
        name = "test_descent_then_stop"

        def step(self, state, ctx):
            return {"X": 0.5 * state.X if state.iteration <= 5 else state.X}

    r = Optimizer(Pipeline(DescentThenStop(), EVALUATE), population_size=4).run(
        sphere_problem(), Stagnation(3) | MaxIterations(100), seed=0
    )
    assert r.stop_reason == "stagnation" and r.iterations == 8
    assert r.history_best[5] < r.history_best[4] and r.history_best[6] == r.history_best[5]


def test_target_cost_is_met_at_equality():
    p = FunctionProblem(lambda X: np.round(np.sum(X * X, axis=1)), [-5] * 2, [5] * 2)
    first = make(6).run(p, MaxIterations(1), seed=4).history_best[0]
    r = make(6).run(p, TargetCost(first) | MaxIterations(20), seed=4)
    assert r.stop_reason == "target_cost" and r.iterations == 0
