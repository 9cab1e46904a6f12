"""minimize() as a scipy user calls it: functions and bounds, scalar or batch, x0; the Result's views."""

import math
import types

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import metaswarm as ms
from metaswarm.base.errors import ConfigError
from metaswarm.core.problem import FunctionProblem, function_bounds, problem_from_reference


def sphere_point(x):
    return float(np.sum((x - 1.0) ** 2))


def sphere_batch(X):
    return np.sum((X - 1.0) ** 2, axis=1)


def sphere_pairs(X):
    return np.zeros((X.shape[0], 2))


def cube_problem(dim=2):
    """A factory returning a Problem: referenced without 'bounds'."""
    return FunctionProblem(sphere_batch, np.full(dim, -3.0), np.full(dim, 3.0), vectorized=True, name="cube")


def not_a_problem():
    return 42


CUBE = cube_problem(3)
FACTORIES = types.SimpleNamespace(cube=cube_problem)


class Box(FunctionProblem):
    """A Problem class: referenced with its own parameters."""

    def __init__(self, dim=2):
        super().__init__(sphere_batch, np.full(dim, -1.0), np.full(dim, 1.0), vectorized=True, name="box")


class ScipyLikeBounds:
    def __init__(self, lb, ub):
        self.lb, self.ub = lb, ub


def test_scalar_and_batch_functions_give_the_same_run():
    a = ms.minimize(sphere_point, [(-5, 5)] * 4, algorithm="pso", evaluations=3000, seed=3)
    b = ms.minimize(sphere_batch, [(-5, 5)] * 4, algorithm="pso", evaluations=3000, seed=3, vectorized=True)
    assert a.best_cost == b.best_cost and np.array_equal(a.best_x, b.best_x)
    assert a.evaluations == 3000 and a.best_cost < 1e-2
    assert np.all(np.abs(a.best_x - 1) < 0.2)


def test_default_algorithm_and_bounds_object():
    r = ms.minimize(sphere_batch, ScipyLikeBounds([-5] * 3, [5] * 3), vectorized=True, iterations=5, seed=1)
    assert r.algorithm == "cmaes" and r.iterations == 5 and r.problem == "sphere_batch"
    r2 = ms.minimize(sphere_batch, ScipyLikeBounds(-5, 5), vectorized=True, iterations=5, seed=1, x0=np.zeros(3))
    assert r2.best_x.shape == (3,)


def test_registered_names_keep_working_and_fill_problem_params():
    r = ms.minimize("rastrigin", "random_search", evaluations=300, seed=1, problem_params={"dim": 3})
    assert r.evaluations == 300 and r.problem_params == {"dim": 3}
    r2 = ms.minimize("rastrigin", algorithm="random_search", evaluations=300, seed=1, problem_params={"dim": 3})
    assert r2 == r


def test_x0_is_in_the_first_population():
    seen = []

    def f(X):
        seen.append(X.copy())
        return sphere_batch(X)

    x0 = np.array([[1.0, 1.0], [0.5, -0.5]])
    r = ms.minimize(f, [(-5, 5)] * 2, algorithm="random_search", evaluations=200, seed=2, vectorized=True, x0=x0)
    assert np.array_equal(seen[0][:2], x0)
    assert r.best_cost == 0.0 and np.array_equal(r.best_x, [1.0, 1.0])
    # as many start points as the population: all of it (and ints are taken as floats)
    seen.clear()
    full = np.arange(20, dtype=int).reshape(10, 2) % 5
    ms.minimize(f, [(-5, 5)] * 2, algorithm="random_search", evaluations=20, seed=2, vectorized=True, x0=full,
                population_size=10)
    assert seen[0].dtype == float and np.array_equal(seen[0], full)


def test_a_bad_batch_shape_is_named():
    with pytest.raises(ConfigError, match=r"sphere_pairs\(X\) returned an array of shape \(2, 2\) for a batch X of shape "
                                          r"\(2, 3\): expected one cost per row, shape \(2,\)"):
        FunctionProblem(sphere_pairs, [-1] * 3, [1] * 3, vectorized=True).evaluate(np.zeros((2, 3)))


@pytest.mark.parametrize("x0, words", [
    (np.zeros(3), "shape (2,)"),
    (np.array([9.0, 0.0]), "outside the bounds"),
    (np.zeros((500, 2)), "more than the first population"),
])
def test_bad_x0_is_named(x0, words):
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
        ms.minimize(sphere_batch, [(-5, 5)] * 2, algorithm="pso", iterations=2, seed=1, vectorized=True, x0=x0)


def test_batch_scalar_mismatch_is_named():
    with pytest.raises(ConfigError, match="returned one number for a batch X of shape .*vectorized=False"):
        ms.minimize(lambda X: float(np.sum(X ** 2)), [(-5, 5)] * 3, vectorized=True, iterations=2, seed=1)
    with pytest.raises(ConfigError, match=r"returned an array of shape \(3,\) for one point.*vectorized=True"):
        ms.minimize(lambda x: x ** 2, [(-5, 5)] * 3, iterations=2, seed=1)
    with pytest.raises(ConfigError, match=r"sphere_batch\(x\) for row 0 \(vectorized=False\) raised AxisError: .* "
                                          r"at x = \[.*\]; .*pass vectorized=True") as info:
        ms.minimize(sphere_batch, [(-5, 5)] * 3, iterations=2, seed=1)
    assert isinstance(info.value.__cause__, np.exceptions.AxisError)  # the user's traceback is kept


def test_column_costs_are_accepted():
    r = ms.minimize(lambda X: sphere_batch(X)[:, None], [(-5, 5)] * 2, vectorized=True, iterations=3, seed=1)
    assert math.isfinite(r.best_cost)


@pytest.mark.parametrize("bounds, words", [
    ([-5, 5], "pairs"),
    ([(-5, 5), (3, 1)], "dimension 1 has low 3.0 >= high 1.0"),
    ([(-5, np.inf)], "finite box"),
    ("abc", "pairs"),
    (ScipyLikeBounds(-1, 1), "dimension open"),
    (ScipyLikeBounds([0, 0], [1, 1, 1]), "lb has 2 values but ub has 3"),
])
def test_bad_bounds_are_named(bounds, words):
    with pytest.raises(ConfigError, match=words):
        ms.minimize(sphere_point, bounds, iterations=2, seed=1)


def test_misuse_of_the_arguments_is_named():
    with pytest.raises(ConfigError, match="bounds: give one"):
        ms.minimize(sphere_point)
    with pytest.raises(ConfigError, match="has its own"):
        ms.minimize("sphere", [(-1, 1)])
    with pytest.raises(ConfigError, match="give the algorithm once"):
        ms.minimize("sphere", "pso", algorithm="de")
    with pytest.raises(ConfigError, match="expected a function"):
        ms.minimize(42, [(-1, 1)])


@settings(max_examples=20)
@given(st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(0.01, 1e3)), min_size=1, max_size=6))
def test_function_bounds_round_trip(pairs):
    bounds = [(lo, lo + width) for lo, width in pairs]
    lower, upper = function_bounds(bounds)
    assert np.array_equal(lower, [b[0] for b in bounds]) and np.array_equal(upper, [b[1] for b in bounds])
    lower2, upper2 = function_bounds(ScipyLikeBounds(lower, upper))
    assert np.array_equal(lower, lower2) and np.array_equal(upper, upper2)


@settings(max_examples=20)
@given(st.integers(1, 5), st.integers(1, 8), st.integers(0, 2**32 - 1))
def test_scalar_problem_equals_batch_problem(d, n, seed):
    X = np.random.default_rng(seed).uniform(-5, 5, (n, d))
    scalar = FunctionProblem(sphere_point, [-5] * d, [5] * d, vectorized=False)
    batch = FunctionProblem(sphere_batch, [-5] * d, [5] * d)
    assert np.array_equal(scalar.evaluate(X), batch.evaluate(X))


def test_result_views_repr_csv_and_plot(tmp_path):
    r = ms.minimize(sphere_batch, [(-5, 5)] * 12, algorithm="pso", vectorized=True, iterations=6, seed=1)
    assert r.x is r.best_x and r.fun == r.best_cost and r.nfev == r.evaluations and r.nit == r.iterations == 6
    assert not r.success and r.status == 1
    assert r.message == "Iteration budget reached (6 iterations) before convergence."
    text = repr(r)
    assert len(text) < 400 and "history" not in text and "(d=12)" in text and "best_cost=" in text
    shown = ", ".join(f"{v:.6g}" for v in r.best_x[:6])
    assert text == (f"Result(algorithm='pso', problem='sphere_batch', best_cost={r.best_cost:.6g}, "
                    f"best_x=[{shown}, ...] (d=12), evaluations={r.evaluations}, iterations=6, "
                    f"stop_reason='max_iterations', seed=1, elapsed_s={r.elapsed_s:.3g})")
    csv = r.to_csv(tmp_path / "h.csv").read_text().splitlines()
    assert csv[0] == "iteration,evaluations,best_cost" and len(csv) == 1 + r.history_best.size
    last = csv[-1].split(",")
    assert int(last[0]) == 6 and int(last[1]) == r.evaluations and float(last[2]) == r.best_cost
    fig = r.plot()
    assert fig.axes[0].get_yscale() == "log" and fig.axes[0].get_title() == "pso on sphere_batch"
    path = r.plot(tmp_path / "c.png", axis="evaluations")
    assert path.stat().st_size > 1000


def test_message_for_runs_without_a_finite_cost():
    r = ms.minimize(lambda X: np.full(X.shape[0], np.nan), [(-1, 1)] * 2, vectorized=True, iterations=2, seed=1)
    assert not r.success and r.status == 3 and "No finite cost" in r.message
    r2 = ms.minimize(lambda X: np.where(X[:, 0] > 0, np.nan, 1.0), [(-1, 1)] * 2, vectorized=True, iterations=2,
                     seed=1, algorithm="pso")
    assert r2.status == 1 and "gave NaN/inf" in r2.message


def test_problem_reference_builds_a_function_problem():
    p = problem_from_reference("tests.core.test_core_minimize:sphere_point", {"bounds": [[-2, 2]] * 3})
    assert p.dimension == 3 and not p.vectorized and p.evaluate(np.ones((2, 3))).tolist() == [0.0, 0.0]
    for ref, params, words in [
        ("nosuchmodule_xyz:f", {"bounds": [[0, 1]]}, "cannot import module"),
        ("tests.core.test_core_minimize:nothing", {"bounds": [[0, 1]]}, "has no attribute"),
        ("tests.core.test_core_minimize:sphere_point", {}, "needs 'bounds'"),
        ("tests.core.test_core_minimize:sphere_point", {"bounds": [[0, 1]], "dim": 3}, "unknown parameter"),
        ("justaname:", {}, "module:function"),
        ("tests.core.test_core_minimize:not_a_problem", {}, "needs the parameter 'bounds'"),
        ("tests.core.test_core_minimize:CUBE", {"dim": 2}, "is a Problem object and takes no parameters, got dim"),
        ("tests.core.test_core_minimize:math", {}, "is a module, not a problem or a function"),
    ]:
        with pytest.raises(ConfigError, match=words):
            problem_from_reference(ref, params)


def test_problem_references_to_factories_classes_and_objects():
    made = problem_from_reference("tests.core.test_core_minimize:cube_problem", {"dim": 4})
    assert isinstance(made, FunctionProblem) and made.dimension == 4 and made.name == "cube"
    nested = problem_from_reference("tests.core.test_core_minimize:FACTORIES.cube", {"dim": 2})  # attribute of an attribute
    assert (nested.name, nested.dimension) == ("cube", 2)
    with pytest.raises(ConfigError, match=r"^problem 'tests.core.test_core_minimize:FACTORIES.nope': module "
                                          r"'tests.core.test_core_minimize' has no attribute 'FACTORIES.nope'$"):
        problem_from_reference("tests.core.test_core_minimize:FACTORIES.nope", {})
    same = problem_from_reference("tests.core.test_core_minimize:CUBE", {})  # the object itself, as it is
    assert type(same).__name__ == "FunctionProblem" and (same.name, same.dimension) == ("cube", 3)
    box = problem_from_reference("tests.core.test_core_minimize:Box", {"dim": 5})
    assert (box.name, box.dimension) == ("box", 5) and box.evaluate(np.ones((1, 5))).tolist() == [0.0]


def test_a_function_reference_in_run_and_experiment_files(tmp_path, capsys):
    import json

    from metaswarm.cli.main import main
    from metaswarm.experiments import load_experiment, run_experiment

    assert main(["run", "--problem", "tests.core.test_core_minimize:sphere_point", "--problem-set", "bounds=[[-2,2],[-2,2]]",
                 "--algorithm", "pso", "--set", "population_size=8", "--iterations", "5", "--seed", "1", "--json",
                 "--quiet"]) == 0
    data = json.loads(capsys.readouterr().out)
    direct = ms.minimize(sphere_point, [(-2, 2)] * 2, algorithm="pso", population_size=8, iterations=5, seed=1)
    assert data["best_x"] == direct.best_x.tolist() and data["problem"] == "tests.core.test_core_minimize:sphere_point"
    spec = tmp_path / "own.toml"
    spec.write_text('title = "own"\nruns = 2\nseed = 1\n[[problems]]\nname = "tests.core.test_core_minimize:sphere_batch"\n'
                    'label = "bowl"\nbounds = [[-2, 2], [-2, 2]]\nvectorized = true\n'
                    '[[algorithms]]\nname = "pso"\npopulation_size = 8\n[termination]\niterations = 5\n')
    report = run_experiment(load_experiment(spec, allowed_modules=["tests"]), tmp_path / "out", workers=1,
                            progress=False)
    assert "bowl" in report.read_text()
