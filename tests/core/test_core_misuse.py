"""Misuse of the engine, problems and results: a one-line MetaswarmError, never an AttributeError."""

import json
import math

import numpy as np
import pytest

from metaswarm import (
    EVALUATE, ConfigError, FunctionProblem, MaxEvaluations, MaxIterations, MetaswarmError, Operator, Optimizer,
    Pipeline, Problem, TargetCost, UsageError,
)
from metaswarm.blocks.boundary import Clip
from metaswarm.tools.config import algorithm_spec
from metaswarm.testing import ShiftedSphere


class Jitter(Operator):
    name = "test_jitter"

    def step(self, state, ctx):
        return {"X": state.X + 0.1 * ctx.rng.standard_normal(state.X.shape)}


def make(n=4):
    return Optimizer(Pipeline(Jitter(), Clip(), EVALUATE), population_size=n)


def sphere(d=3):
    return FunctionProblem(lambda X: np.sum(X * X, axis=1), [-5] * d, [5] * d, name="sphere3")


# ------------------------------------------------------------------------------ ask / tell
def test_ask_before_start():
    with pytest.raises(UsageError, match=r"nothing to ask: call start\(\) first"):
        make().ask()


def test_tell_before_start():
    with pytest.raises(UsageError, match=r"tell\(\) without a run: call start\(\) first"):
        make().tell(np.zeros(4))


def test_state_before_start():
    with pytest.raises(UsageError, match=r"no run started"):
        make().state  # noqa: B018


def test_tell_twice_for_one_ask():
    opt = make().start(sphere(), MaxIterations(3), seed=0)
    X = opt.ask()
    opt.tell(sphere().evaluate(X))
    with pytest.raises(UsageError, match=r"tell\(\) without ask\(\)"):
        opt.tell(sphere().evaluate(X))


def test_tell_without_ask_after_start():
    opt = make().start(sphere(), MaxIterations(3), seed=0)
    with pytest.raises(UsageError, match=r"tell\(\) without ask\(\)"):
        opt.tell(np.zeros(4))


@pytest.mark.parametrize("costs, shown", [(np.zeros(3), r"\(3,\)"), (np.zeros((4, 1)), r"\(4, 1\)"), (1.0, r"\(\)")])
def test_tell_with_the_wrong_shape(costs, shown):
    opt = make().start(sphere(), MaxIterations(1), seed=0)
    opt.ask()
    with pytest.raises(UsageError, match=rf"tell\(\) expects 4 costs, got an array of shape {shown}"):
        opt.tell(costs)
    opt.tell(np.zeros(4))  # the failed tell() changed nothing: the right one is still accepted


def test_tell_with_something_that_is_not_numbers():
    opt = make().start(sphere(), MaxIterations(1), seed=0)
    opt.ask()
    with pytest.raises(UsageError, match=r"tell\(\) expects 4 numbers, got str"):
        opt.tell("abcd")


def test_ask_and_tell_after_the_run_is_over():
    opt = make().start(sphere(), MaxIterations(1), seed=0)
    while not opt.done:
        opt.tell(np.zeros(len(opt.ask())))
    with pytest.raises(UsageError, match="the run is over"):
        opt.ask()
    with pytest.raises(UsageError, match="the run is over"):
        opt.tell(np.zeros(4))


def test_usage_errors_are_metaswarm_errors():
    assert issubclass(UsageError, MetaswarmError)


def test_start_without_a_problem():
    with pytest.raises(UsageError, match=r"start\(\) needs a problem \(an object with lower and upper bounds\), got None"):
        make().start(None)
    with pytest.raises(UsageError, match="got None"):
        make().run(None, MaxIterations(1))


@pytest.mark.parametrize("termination", [100, "max_iterations", 1.5])
def test_run_with_a_number_for_termination(termination):
    with pytest.raises(ConfigError, match=rf"termination = {termination!r} is invalid: pass a Termination such as MaxIterations\(100\)"):
        make().run(sphere(), termination)


# ------------------------------------------------------------------------------ copies
def test_ask_hands_out_positions_that_cannot_be_written_to():
    opt = make().start(sphere(), MaxIterations(2), seed=0)
    X = opt.ask()
    kept = opt.state.X.copy()
    with pytest.raises(ValueError, match="read-only"):
        X[:] = 123.0
    assert np.array_equal(opt.state.X, kept)
    assert np.array_equal(opt.ask(), kept)
    mine = X.copy()  # a copy is the caller's own
    mine[:] = 123.0
    assert np.array_equal(opt.state.X, kept)


class EditsInPlace(Problem):
    """Scores the row, then scribbles over it (a careless problem)."""

    name = "edits_in_place"

    def __init__(self):
        super().__init__([-5] * 2, [5] * 2)

    def evaluate(self, X):
        f = np.sum(X * X, axis=1)
        X[:] = 99.0
        return f


class EditsACopy(EditsInPlace):
    """Clips a copy of its input in place before scoring it (a careful problem)."""

    name = "edits_a_copy"

    def evaluate(self, X):
        X = X.copy()
        np.clip(X, -1.0, 1.0, out=X)
        return np.sum(X * X, axis=1)


def test_a_problem_that_writes_into_its_input_gets_an_error_naming_it():
    with pytest.raises(ConfigError, match=r"problem 'edits_in_place': its evaluate\(\) wrote into the positions it "
                                          r"was given \(assignment destination is read-only\).*X = X.copy\(\)"):
        make(6).run(EditsInPlace(), MaxIterations(5), seed=2)


def test_a_problem_that_writes_into_a_copy_runs_as_before():
    r = make(6).run(EditsACopy(), MaxIterations(5), seed=2)
    assert r.iterations == 5
    assert np.all(np.abs(r.best_x) <= 5)
    assert float(np.sum(np.clip(r.best_x, -1, 1) ** 2)) == r.best_cost


def test_a_function_that_writes_into_its_point_gets_an_error_naming_it():
    def scribble(x):
        x[0] = 0.0
        return float(x @ x)

    problem = FunctionProblem(scribble, [-5] * 2, [5] * 2, vectorized=False)
    with pytest.raises(ConfigError, match=r"wrote into the positions it was given.*read-only"):
        make(6).run(problem, MaxIterations(5), seed=2)


def test_a_problem_that_writes_into_its_input_fails_the_same_on_a_thread_pool():
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool, pytest.raises(ConfigError, match="'edits_in_place': its evaluate"):
        make(6).run(EditsInPlace(), MaxIterations(5), seed=2, workers=pool)


def test_a_problem_that_writes_into_its_input_fails_the_same_on_worker_processes():
    # each worker gets its block as a copy of its own; it is read-only there too
    with pytest.raises(ConfigError, match="'edits_in_place': its evaluate"):
        make(6).run(EditsInPlace(), MaxIterations(5), seed=2, workers=2)


def test_a_batch_the_run_hands_out_stays_as_it_was_after_the_run_moves_on():
    opt = make().start(sphere(), MaxIterations(3), seed=0)
    first = opt.ask()
    kept = first.copy()
    opt.tell(sphere().evaluate(first))
    opt.tell(sphere().evaluate(opt.ask()))
    assert np.array_equal(first, kept)


# ------------------------------------------------------------------------------ bounds
@pytest.mark.parametrize("lower, upper", [(-1.5e308, 1.5e308), ([0, -1.5e308], [1, 1.5e308])])
def test_bounds_whose_width_overflows_are_refused(lower, upper):
    with pytest.raises(ConfigError, match=r"bounds of dimension \d \(.*\) are too far apart: their width overflows"):
        FunctionProblem(lambda X: X[:, 0], lower, upper)


class Box:
    """Not a Problem: anything with bounds can be started on; its bounds are checked the same way."""

    def __init__(self, lower, upper):
        self.lower, self.upper = lower, upper


@pytest.mark.parametrize(
    "box, message",
    [
        (Box([-1.5e308], [1.5e308]), "width overflows"),
        (Box([1.0], [0.0]), "lower < upper"),
        (Box([0.0, 0.0], [1.0, 1.0, 1.0]), "same length"),
        (Box([], []), "non-empty"),
    ],
)
def test_start_checks_the_bounds_of_what_it_is_given(box, message):
    with pytest.raises(ConfigError, match=message):
        make().start(box, MaxIterations(1), seed=0)


# ------------------------------------------------------------------------------ termination
def test_target_met_by_the_initial_population_stops_before_iteration_one():
    seen = []

    class Watch(Jitter):
        def step(self, state, ctx):
            seen.append(state.iteration)
            return super().step(state, ctx)

    r = Optimizer(Pipeline(Watch(), Clip(), EVALUATE), population_size=5).run(
        sphere(), TargetCost(1e9) | MaxIterations(50), seed=0
    )
    assert r.stop_reason == "target_cost" and r.iterations == 0 and r.evaluations == 5
    assert seen == [] and len(r.history_best) == 1


def test_a_pipeline_without_evaluation_is_refused_when_built():
    with pytest.raises(ConfigError, match="the pipeline of phase 1 has no evaluation step"):
        Optimizer(Pipeline(Jitter(), Clip()))
    with pytest.raises(ConfigError, match="phase 1 has no evaluation step"):
        algorithm_spec({"steps": ["uniform_sample"]}).build()


# ------------------------------------------------------------------------------ results
def _strict_json(text):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_result_json_is_standard_even_with_nan_and_inf():
    p = FunctionProblem(lambda X: np.full(len(X), np.nan), [-1, -1], [1, 1])
    r = make().run(p, MaxEvaluations(8), seed=0)
    assert r.best_cost == math.inf and np.all(np.isnan(r.best_x))
    r.params = {"sigma": math.nan, "nested": {"limit": -math.inf, "values": [1.0, math.inf]}}
    d = _strict_json(r.to_json())
    assert d["best_x"] == ["nan", "nan"] and d["best_cost"] == "inf"
    assert d["params"] == {"sigma": "nan", "nested": {"limit": "-inf", "values": [1.0, "inf"]}}
    back = type(r).from_json(r.to_json())
    assert np.all(np.isnan(back.best_x)) and back.best_cost == math.inf and back == r


def test_result_json_of_a_normal_run_round_trips():
    r = make().run(ShiftedSphere(3), MaxIterations(3), seed=1)
    back = type(r).from_json(r.to_json())
    assert back == r and np.array_equal(back.best_x, r.best_x) and back.best_cost == r.best_cost
