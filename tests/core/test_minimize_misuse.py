"""Library misuse at the boundary with user code: what a user's function or callback returns,
flags, budgets, dimensions, workers. Always a one-line MetaswarmError, never a traceback or a
silently wrong run."""

import pickle
from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest

import metaswarm as ms
from metaswarm.base.errors import ConfigError, LimitError, UsageError
from metaswarm.constraints.functions import user_values
from metaswarm.core.problem import FunctionProblem
from metaswarm.minimize import MAX_DIMENSION


def sphere(x):
    return float(np.sum(x * x))


def raises_on_the_right(x):
    if x[0] > 0:
        raise RuntimeError("model diverged")
    return float(x @ x)


@pytest.mark.parametrize("value, shown", [
    ("1.5", r"'1\.5' \(str\).*a cost must be a real number \(a string is not parsed as a number\)"),
    (b"2", r"b'2' \(bytes\)"),
    (1 + 2j, r"\(1\+2j\) \(complex\)"),
    ({"cost": 1.0}, r"\{'cost': 1\.0\} \(dict\)"),
    (None, r"None \(NoneType\)"),
    (True, r"True \(bool\)"),
    (np.array([1 + 0j]), r".*\(complex128\)"),
    ([1.0, "x"], r"'x' \(str\)"),
])
def test_a_cost_that_is_not_a_real_number_is_refused_with_the_function_row_and_value(value, shown):
    with pytest.raises(ConfigError, match=r"^bad\(x\) for row 0 \(vectorized=False\) returned " + shown):
        FunctionProblem(_named("bad", value), [-1, -1], [1, 1], vectorized=False).evaluate(np.zeros((1, 2)))


@pytest.mark.parametrize("value", [10**400, -(10**400), [1.0, 10**400]])
def test_a_cost_beyond_the_largest_float_is_refused_not_a_traceback(value):
    with pytest.raises(ConfigError, match=r"^bad\(x\) for row 0 \(vectorized=False\) returned .*(beyond the largest "
                                          r"float|expected real numbers \(int too large)"):
        FunctionProblem(_named("bad", value), [-1, -1], [1, 1], vectorized=False).evaluate(np.zeros((1, 2)))


def _named(name, value):
    def f(x):
        return value
    f.__name__ = name
    return f


def test_the_row_of_a_bad_value_in_a_batch_is_named():
    def batch(X):
        out = list(np.sum(X * X, axis=1))
        out[2] = "n/a"
        return out

    X = np.arange(8.0).reshape(4, 2) / 10
    with pytest.raises(ConfigError, match=r"batch\(X\) with a batch X of shape \(4, 2\) \(vectorized=True\) returned "
                                          r"'n/a' \(str\) at row 2 \(x = \[0\.4, 0\.5\]\)"):
        FunctionProblem(batch, [-1, -1], [1, 1], vectorized=True).evaluate(X)


def test_real_numbers_of_any_kind_are_costs():
    assert user_values(np.float32(1.5), "f").item() == 1.5
    assert user_values(Fraction(1, 4), "f").item() == 0.25
    with pytest.raises(ConfigError, match=r"Decimal\('0\.5'\) \(Decimal\)"):  # not a numbers.Real
        user_values([Decimal("0.5")], "f")
    assert user_values([1, 2.5, np.int64(3)], "f").tolist() == [1.0, 2.5, 3.0]
    assert np.isnan(user_values(float("nan"), "f"))  # a number: the engine treats it as worst


def test_a_string_cost_in_minimize_is_one_line():
    with pytest.raises(ConfigError) as info:
        ms.minimize(lambda x: "1.5", [(-1, 1)] * 2, seed=1)
    assert "\n" not in str(info.value) and "'1.5' (str)" in str(info.value)


def test_a_constraint_value_that_is_not_a_number_is_refused():
    with pytest.raises(ConfigError, match=r"constraint 1 \(ineq\)\(x\) .* returned 'yes' \(str\).*a constraint value "
                                          r"must be a real number"):
        ms.minimize(sphere, [(-1, 1)] * 2, constraints={"type": "ineq", "fun": lambda x: "yes"}, seed=1)


def test_a_function_that_raises_is_named_with_the_point():
    with pytest.raises(ConfigError, match=r"raises_on_the_right\(x\) for row \d+ \(vectorized=False\) raised "
                                          r"RuntimeError: model diverged at x = \[") as info:
        ms.minimize(raises_on_the_right, [(-1, 1)] * 2, seed=1)
    assert isinstance(info.value.__cause__, RuntimeError)


def test_a_function_that_raises_inside_a_worker_is_the_same_one_line_error():
    with pytest.raises(ConfigError, match=r"raises_on_the_right\(x\) .* raised RuntimeError: model diverged"):
        ms.minimize(raises_on_the_right, [(-1, 1)] * 2, seed=1, maxfev=200, workers=2)


@pytest.mark.parametrize("keyword", ["vectorized", "progress", "polish"])
@pytest.mark.parametrize("value", ["yes", 1, "False"])
def test_flags_must_be_bools(keyword, value):
    with pytest.raises(ConfigError, match=f"{keyword} = .* is invalid: must be True or False"):
        ms.minimize(sphere, [(-1, 1)] * 2, maxiter=2, **{keyword: value})


def test_callbacks_that_are_not_callable():
    with pytest.raises(ConfigError, match=r"callbacks\[1\] = 42 is not callable"):
        ms.minimize(sphere, [(-1, 1)] * 2, maxiter=2, callbacks=[lambda s, c: None, 42])
    with pytest.raises(ConfigError, match=r"write callbacks=\[f\]"):
        ms.minimize(sphere, [(-1, 1)] * 2, maxiter=2, callbacks=lambda s, c: None)
    with pytest.raises(ConfigError, match="callback = 'print' is not callable"):
        ms.minimize(sphere, [(-1, 1)] * 2, maxiter=2, callback="print")
    with pytest.raises(ConfigError, match="callback returned 'stop'"):
        ms.minimize(sphere, [(-1, 1)] * 2, maxiter=2, callback=lambda xk: "stop")


def test_a_callback_cannot_change_the_run_or_its_reported_best():
    plain = ms.minimize(sphere, [(-1, 1)] * 2, algorithm="pso", maxiter=10, seed=1)
    attempts = []

    def vandal(state, ctx):
        state.best_x = np.full(2, 99.0)  # rebinding the view's field changes nothing
        state.best_cost = -1.0
        try:
            state.X[:] = 99.0
        except ValueError as exc:
            attempts.append(str(exc))

    r = ms.minimize(sphere, [(-1, 1)] * 2, algorithm="pso", maxiter=10, seed=1, callbacks=[vandal])
    assert r == plain and len(attempts) == 10 and "read-only" in attempts[0]
    assert np.all(np.abs(r.best_x) <= 1)


def test_a_callback_writing_into_the_state_gets_one_line():
    def writes(state, ctx):
        state.best_x[0] = 99.0

    with pytest.raises(ConfigError, match=r"callback writes raised ValueError after iteration 1: .*read-only"):
        ms.minimize(sphere, [(-1, 1)] * 2, algorithm="pso", maxiter=10, seed=1, callbacks=[writes])


@pytest.mark.parametrize("kwargs, words", [
    ({"termination": ms.MaxEvaluations(100), "evaluations": 200}, "give the budget once"),
    ({"termination": ms.MaxEvaluations(100), "maxiter": 3}, "give the budget once"),
    ({"iterations": 5, "maxiter": 6}, "iterations is given twice, 5 and 6 \\(as maxiter\\)"),
    ({"evaluations": 500, "maxfev": 600}, "evaluations is given twice"),
    ({"termination": 100}, "termination = 100 is invalid"),
    ({"tol": -1}, "tol = -1 is invalid"),
    ({"atol": "0.1"}, "atol = '0.1' is invalid"),
    ({"options": [("maxiter", 3)]}, "options: expected a dict"),
    ({"rng": "seed"}, "rng = 'seed' is invalid"),
])
def test_contradictory_or_bad_budgets_are_refused(kwargs, words):
    with pytest.raises(ConfigError, match=words):
        ms.minimize(sphere, [(-1, 1)] * 2, **kwargs)


def test_the_same_budget_twice_is_fine():
    assert ms.minimize(sphere, [(-1, 1)] * 2, evaluations=300, maxfev=300, seed=1).nfev == 300


def test_an_absurd_dimension_is_one_line():
    with pytest.raises(LimitError, match=f"over the limit of {MAX_DIMENSION:,}"):
        ms.minimize(sphere, ms_bounds(MAX_DIMENSION + 1), x0=np.zeros(MAX_DIMENSION + 1))


def test_a_run_too_big_for_memory_is_refused_before_it_starts(monkeypatch):
    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "256")
    with pytest.raises(LimitError, match=r"a run of cmaes in dimension 200 needs about .* METASWARM_MAX_MEMORY_MB"):
        ms.minimize(sphere, [(-1, 1)] * 200, algorithm="cmaes", options={"population_size": 200_000})
    with pytest.raises(LimitError, match="a run of jade in dimension 100,000"):
        ms.minimize(sphere, ms_bounds(100_000), x0=np.zeros(100_000))


def ms_bounds(d):
    from scipy.optimize import Bounds

    return Bounds(-1.0, 1.0)


def test_pickling_an_optimizer_mid_run_is_refused():
    opt = ms.get_registry().make_algorithm("cmaes")
    problem = FunctionProblem(lambda X: np.sum(X * X, axis=1), [-1] * 3, [1] * 3)
    pickle.dumps(opt)  # before a run: its configuration
    opt.start(problem, ms.MaxIterations(5), seed=1)
    opt.tell(problem.evaluate(opt.ask()))
    with pytest.raises(UsageError, match="cannot pickle optimizer 'cmaes' in the middle of a run"):
        pickle.dumps(opt)
