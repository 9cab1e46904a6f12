"""The small public surface of the core: minimize, pipelines, operators, states, problems, results."""

import math

import numpy as np
import pytest
from hypothesis import given, settings

from metaswarm import (
    EVALUATE, ConfigError, FunctionProblem, MaxEvaluations, MaxIterations, Operator, Optimizer, Phase, Pipeline,
    Problem, Result, RunContext, Schedule, SwarmState, UniformInit, UnknownNameError, chain, minimize,
)
from metaswarm.blocks.boundary import Clip, Reflect
from metaswarm.testing.strategies import benchmark_problems

DEFAULT_BENCHMARKS = {
    "sphere", "ellipsoid", "rosenbrock", "rastrigin", "ackley", "griewank", "schwefel", "levy", "zakharov",
    "styblinski_tang",
}


# ------------------------------------------------------------------------------ minimize
def test_minimize_by_names_spends_the_budget_and_reports_them():
    r = minimize("sphere", "random_search", evaluations=100, seed=1, problem_params={"dim": 3}, population_size=20)
    assert r.evaluations == 100 and r.iterations == 4 and r.stop_reason == "max_evaluations"
    assert r.algorithm == "random_search" and r.problem == "sphere" and r.best_x.shape == (3,)
    assert r.params == {"population_size": 20}
    assert r == minimize("sphere", "random_search", evaluations=100, seed=1, problem_params={"dim": 3}, population_size=20)


def test_minimize_passes_callbacks_on():
    seen = []
    r = minimize("sphere", "random_search", iterations=5, seed=1, callbacks=[lambda s, c: seen.append(s.iteration)],
                 problem_params={"dim": 2})
    assert seen == [1, 2, 3, 4, 5] and r.iterations == 5


def test_minimize_with_objects_and_keyword_limits():
    p = FunctionProblem(lambda X: np.sum(X * X, axis=1), [-1] * 2, [1] * 2, name="bowl")
    opt = Optimizer(Pipeline(UniformInit(population_size=5), EVALUATE), population_size=5)
    assert minimize(p, opt, iterations=3, seed=0).iterations == 3
    assert minimize(p, opt, MaxEvaluations(12), seed=0).evaluations == 12
    r = minimize(p, opt, target=10.0, iterations=50, seed=0)
    assert r.stop_reason == "target_cost" and r.iterations == 0
    assert minimize(p, opt, seed=0).iterations == opt.planned_iterations  # no limit given: the planned length


def test_minimize_refuses_hyperparameters_for_a_built_optimizer_and_unknown_names():
    p = FunctionProblem(lambda X: X[:, 0], [0], [1])
    opt = Optimizer(Pipeline(EVALUATE), population_size=2)
    with pytest.raises(ConfigError, match="hyperparameters go with an algorithm name; an Optimizer object is already built"):
        minimize(p, opt, iterations=1, population_size=3)
    with pytest.raises(UnknownNameError, match="unknown algorithm 'nope'"):
        minimize(p, "nope", iterations=1)
    with pytest.raises(UnknownNameError, match="unknown problem 'nope'"):
        minimize("nope", opt, iterations=1)


# ------------------------------------------------------------------------------ pipelines
def test_pipelines_flatten_concatenate_compare_and_print():
    a, b = Clip(), Reflect()
    p = Pipeline(a, Pipeline(b, EVALUATE))
    assert p == Pipeline(a, b, EVALUATE) == chain(a, b, EVALUATE) == Pipeline(a) + Pipeline(b, EVALUATE)
    assert p != Pipeline(b, a, EVALUATE) and p != (a, b, EVALUATE)
    assert list(p) == [a, b, EVALUATE] and len(p) == 3 and p.operators == (a, b)
    assert (Pipeline(a) + EVALUATE).evaluations_per_pass == 1
    assert repr(p) == "Pipeline(Clip(velocity='keep'), Reflect(velocity='keep'), EVALUATE)"
    with pytest.raises(TypeError, match="a pipeline step must be an Operator or EVALUATE, not str"):
        Pipeline(a, "evaluate")


def test_evaluate_marker_is_one_value():
    import pickle

    assert pickle.loads(pickle.dumps(EVALUATE)) is EVALUATE
    assert EVALUATE == type(EVALUATE)() and EVALUATE != Clip() and hash(EVALUATE) == hash(type(EVALUATE)())
    assert repr(EVALUATE) == "EVALUATE" and EVALUATE.name == "evaluate"


def test_schedules_compare_and_print():
    s = Schedule([Phase(Pipeline(Clip(), EVALUATE), share=0.5), Pipeline(EVALUATE)])
    assert s == Schedule([Phase(Pipeline(Clip(), EVALUATE), share=0.5), Phase(Pipeline(EVALUATE))])
    assert s != Schedule([Phase(Pipeline(EVALUATE))]) and s != "schedule"
    assert Schedule.of(s) is s and Schedule.of([Clip(), EVALUATE]) == Schedule([Phase(Pipeline(Clip(), EVALUATE))])
    assert repr(s).startswith("Schedule([Phase(pipeline=Pipeline(Clip(velocity='keep'), EVALUATE), share=0.5")
    assert s.operators == (Clip(),)


def test_operators_print_compare_and_hash_by_hyperparameters():
    u = UniformInit(population_size=7)
    assert repr(u) == "UniformInit(population_size=7, velocity_scale=0.1)"
    assert u == UniformInit(population_size=7) and u != UniformInit(population_size=8) and u != Clip()
    assert hash(u) == hash(UniformInit(population_size=7)) and len({u, UniformInit(population_size=7), Clip()}) == 2


def test_an_operator_without_step_says_so():
    with pytest.raises(NotImplementedError):
        Operator().step(None, None)
    assert Operator().setup(None, None) is None


# ------------------------------------------------------------------------------ state and context
def test_swarm_state_copy_fields_best_and_repr():
    X = np.arange(6.0).reshape(3, 2)
    s = SwarmState(X=X, costs=np.array([3.0, 1.0, 2.0]), best_x=None, best_cost=math.inf, iteration=2, evaluations=6)
    assert np.array_equal(s.global_best(), X[1])  # no best yet: the population's lowest cost
    s.update({"best_x": X[2]})
    assert np.array_equal(s.global_best(), X[2])
    c = s.copy()
    c.X[0, 0] = 99.0
    assert s.X[0, 0] == 0.0 and "X" in c and "V" not in c and set(c.fields()) == set(s.fields())
    assert repr(s) == "SwarmState(X=(3, 2), costs=(3,), best_x=(2,), best_cost=inf, iteration=2, evaluations=6)"


def test_run_context_for_bounds_and_progress():
    ctx = RunContext.for_bounds([0, -2], [1, 2], seed=3, planned_iterations=10)
    assert ctx.lower.dtype == float and ctx.upper.dtype == float and ctx.span.dtype == float
    assert np.array_equal(ctx.span, [1.0, 4.0]) and ctx.dimension == 2
    assert ctx.planned_iterations == 10 and ctx.rng.random() == np.random.default_rng(3).random()
    assert ctx.progress(5) == 0.5 and ctx.progress(10) == 1.0 and ctx.progress(25) == 1.0


# ------------------------------------------------------------------------------ problems
def test_problem_attributes_decode_and_repr():
    p = FunctionProblem(lambda X: X[:, 0], [0, 0], [1, 2], name="flat", description="a plane",
                        optimum_cost=0.0, optimum_x=[0, 0])
    assert p.name == "flat" and p.description == "a plane" and p.dimension == 2
    assert repr(p) == "<FunctionProblem 'flat' d=2>"
    assert not p.lower.flags.writeable and not p.upper.flags.writeable
    assert p.optimum_x.dtype == float and p.optimum_cost == 0.0
    assert np.array_equal(p.decode([1, 2]), [1.0, 2.0]) and p.decode([1, 2]).dtype == float
    assert Problem([0], [1]).name == "problem"
    with pytest.raises(NotImplementedError):
        Problem([0], [1]).evaluate(np.zeros((1, 1)))


def test_scalar_bounds_broadcast():
    p = FunctionProblem(lambda X: X[:, 0], 0.0, [1, 2, 3])
    assert p.dimension == 3 and np.array_equal(p.lower, [0.0, 0.0, 0.0])


# ------------------------------------------------------------------------------ results
def test_result_saves_and_loads(tmp_path):
    p = FunctionProblem(lambda X: np.sum(X * X, axis=1), [-1] * 2, [1] * 2, name="bowl")
    r = Optimizer(Pipeline(Clip(), EVALUATE), population_size=3).run(p, MaxIterations(2), seed=5)
    r.save(tmp_path / "r.json")
    back = Result.from_json((tmp_path / "r.json").read_text())
    assert back == r and back.history_iterations.dtype == np.int64 and back.history_best.dtype == float
    assert back.best_x.dtype == float and back.elapsed_s == r.elapsed_s and back.seed == 5
    assert Result.from_dict({**r.to_dict(), "unknown_field": 1}) == r
    assert (tmp_path / "r.json").read_text().startswith('{\n  "best_x": [\n    ')  # indented by two


def test_result_from_hand_written_json_has_the_documented_types():
    """Integers where floats are expected and empty histories still give float and int64 arrays."""
    d = {"best_x": [1, 2], "best_cost": 3, "evaluations": 0, "iterations": 0, "stop_reason": "running", "seed": 1,
         "elapsed_s": "inf", "history_iterations": [], "history_evaluations": [], "history_best": []}
    r = Result.from_dict(d)
    assert r.best_x.dtype == float and r.history_best.dtype == float and r.elapsed_s == math.inf
    assert r.history_iterations.dtype == np.int64 and r.history_evaluations.dtype == np.int64
    assert r.best_cost == 3.0 and isinstance(r.best_cost, float)
    assert r != "result" and (r == "result") is False


# ------------------------------------------------------------------------------ hypothesis strategies
def test_benchmark_problem_strategy_draws_every_default_function():
    seen = set()

    dims = set()

    @settings(max_examples=300, database=None, derandomize=True)
    @given(benchmark_problems(max_dim=3))
    def draw(problem):
        seen.add(problem.name)
        dims.add(problem.dimension)

    draw()
    assert seen == DEFAULT_BENCHMARKS and dims == {1, 2, 3}


def test_benchmark_problem_strategy_keeps_to_the_names_given():
    seen = set()

    @settings(max_examples=30, database=None, derandomize=True)
    @given(benchmark_problems(names=["levy", "sphere", "not_registered"], max_dim=2))
    def draw(problem):
        seen.add(problem.name)

    draw()
    assert seen == {"levy", "sphere"}


def test_unknown_name_error_lists_the_known_names_sorted():
    e = UnknownNameError("operator", "clamp", ["reflect", "clip"])
    assert str(e) == "unknown operator 'clamp' (did you mean 'clip'?); known operators: clip, reflect"
    assert (e.kind, e.name, e.known) == ("operator", "clamp", ["clip", "reflect"])
    assert str(UnknownNameError("command", "go", [])) == "unknown command 'go'; known commands: (none)"
    assert isinstance(e, KeyError) and isinstance(e, ConfigError)


def test_random_search_draws_its_population_anew_each_iteration_without_velocities():
    from metaswarm.registry import get_registry

    opt = get_registry().make_algorithm("random_search", population_size=7)
    p = FunctionProblem(lambda X: np.sum(X * X, axis=1), [-1] * 2, [1] * 2)
    opt.start(p, MaxIterations(3), seed=0)
    batches = []
    while not opt.done:
        X = opt.ask()
        batches.append(X)
        opt.tell(p.evaluate(X))
    assert [len(b) for b in batches] == [7, 7, 7, 7] and "V" not in opt.state
    assert not np.any(np.isin(batches[1], batches[0]))


def test_validation_errors_become_one_line_per_problem():
    from pydantic import BaseModel, ConfigDict, Field, ValidationError

    from metaswarm.base.errors import config_error, format_validation_error

    class Model(BaseModel):
        model_config = ConfigDict(extra="forbid")
        size: int = Field(ge=1)
        rate: float = Field(0.5, gt=0)

    with pytest.raises(ValidationError) as exc:
        Model(rate=-1.0, colour="red")
    text = format_validation_error("algorithm 'x'", exc.value)
    assert text == (
        "algorithm 'x': missing required field 'size'; "
        "algorithm 'x': rate = -1.0 is invalid: Input should be greater than 0; "
        "algorithm 'x': unknown field 'colour'"
    )
    err = config_error("operator 'y'", exc.value)
    assert isinstance(err, ConfigError) and str(err).startswith("operator 'y': missing required field 'size'")

    class Nested(BaseModel):
        inner: Model

    with pytest.raises(ValidationError) as exc:
        Nested(inner={"size": 0})
    assert format_validation_error("run", exc.value) == "run: inner.size = 0 is invalid: Input should be greater than or equal to 1"
    with pytest.raises(ValidationError) as exc:
        Model.model_validate("not a table")
    assert format_validation_error("run", exc.value).startswith("run: (value) = 'not a table' is invalid: ")


def test_schedule_total_length_counts_every_phase():
    p = Pipeline(EVALUATE)
    three = Schedule([Phase(p, iterations=2), Phase(p, iterations=3), Phase(p, iterations=4)])
    assert three.phase_ends(100) == [2, 5] and three.total_length(100) == 9
    assert Schedule([Phase(p, iterations=2), Phase(p, share=0.1), Phase(p)]).total_length(100) is None
    assert Schedule([Phase(p, share=0.25), Phase(p, iterations=4), Phase(p, share=0.5)]).total_length(100) == 79
    assert Schedule([Phase(p, share=0.5)]).total_length(10) == 5 and Schedule([Phase(p, share=0.01)]).total_length(10) == 1


def test_a_pickled_optimizer_carries_its_configuration_but_not_its_run():
    import pickle

    from metaswarm import UsageError

    opt = Optimizer(Pipeline(Clip(), EVALUATE), population_size=3, name="mine", may_leave_box=True)
    p = FunctionProblem(lambda X: X[:, 0], [0], [1])
    opt.run(p, MaxIterations(2), seed=0)
    clone = pickle.loads(pickle.dumps(opt))
    assert clone.name == "mine" and clone.may_leave_box and clone.schedule == opt.schedule
    assert not clone.done
    with pytest.raises(UsageError, match="no run started"):
        clone.state  # noqa: B018
    with pytest.raises(UsageError, match=r"call start\(\) first"):
        clone.ask()


def test_result_repr_plot_and_json_round_trip_details():
    from metaswarm import Result, minimize

    r = minimize(lambda X: np.sum(X * X, axis=1), [(-1, 1)] * 2, algorithm="random_search", vectorized=True,
                    iterations=3, seed=1, population_size=4)
    assert "..." not in repr(r) and f"best_x=[{r.best_x[0]:.6g}, {r.best_x[1]:.6g}] (d=2)" in repr(r)
    fig = r.plot(axis="iterations")
    assert fig.axes[0].get_lines()[0].get_xdata().tolist() == r.history_iterations.tolist()
    fig = r.plot(axis="evaluations")
    assert fig.axes[0].get_lines()[0].get_xdata().tolist() == r.history_evaluations.tolist()
    d = r.to_dict()
    d["best_x"] = [1, 0]  # whole numbers, as a hand-written file may have them
    back = Result.from_dict(d)
    assert back.best_x.dtype == float and back.best_x.tolist() == [1.0, 0.0]


def test_checkpoint_outside_a_callback_is_a_usage_error():
    from metaswarm import MaxIterations, get_registry
    from metaswarm.base.errors import UsageError
    from metaswarm.testing import ShiftedSphere

    opt = get_registry().make_algorithm("pso", population_size=4)
    opt.start(ShiftedSphere(2), MaxIterations(3), seed=0)
    opt.ask()
    with pytest.raises(UsageError, match=r"^a checkpoint is taken between iterations: call checkpoint\(\) from a "
                                         r"callback, or pass checkpoint=FILE to start\(\) or run\(\)$"):
        opt.checkpoint()
