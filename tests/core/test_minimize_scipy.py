"""A scipy user's script runs unchanged with metaswarm.minimize: one test per keyword, the
OptimizeResult-like Result, and the default algorithm's convergence against scipy's figures."""

import inspect

import numpy as np
import pytest
from scipy.optimize import Bounds, differential_evolution

import metaswarm as ms
from metaswarm.base.errors import ConfigError, UnknownNameError
from metaswarm.minimize import SCIPY_EQUIVALENTS, default_algorithm, default_evaluations


def sphere(x):
    return float(np.sum(x * x))


def shifted(x, centre):
    return float(np.sum((x - centre) ** 2))


def rastrigin(x):
    return float(10 * x.size + np.sum(x * x - 10 * np.cos(2 * np.pi * x)))


# ------------------------------------------------------------------------------ the default
def test_the_default_beats_scipys_de_on_a_3d_sphere():
    r = ms.minimize(sphere, [(-5, 5)] * 3, seed=1)
    de = differential_evolution(sphere, [(-5, 5)] * 3, rng=1)
    assert r.algorithm == "cmaes" and r.stop_reason == "convergence" and r.success and r.status == 0
    assert r.fun <= 1e-8 and r.nfev <= de.nfev
    assert r.nfev == r.history_evaluations[-1]  # the polish is in the count


def test_the_default_converges_on_a_10d_sphere_and_finds_rastrigins_minimum_in_5d():
    r = ms.minimize(sphere, [(-5, 5)] * 10, seed=2)
    assert r.success and r.fun <= 1e-8 and r.nfev < default_evaluations(10)
    r = ms.minimize(rastrigin, [(-5.12, 5.12)] * 5, seed=2)
    assert r.fun <= 1e-8


def test_the_default_choice_and_budget():
    assert default_algorithm(10) == "cmaes" and default_algorithm(500) == "jade"
    assert default_algorithm(3, constrained=True) == "jade"
    assert default_evaluations(2) == 50_000 and default_evaluations(10) == 200_000


def test_polish_counts_its_evaluations_and_can_be_turned_off():
    polished = ms.minimize(sphere, [(-5, 5)] * 4, seed=3)
    rough = ms.minimize(sphere, [(-5, 5)] * 4, seed=3, polish=False)
    assert rough.iterations == polished.iterations and rough.nfev < polished.nfev
    assert polished.fun <= rough.fun


# ------------------------------------------------------------------------------ one test per keyword
def test_args():
    centre = np.array([1.0, -2.0])
    r = ms.minimize(shifted, [(-5, 5)] * 2, args=(centre,), seed=1)
    assert np.abs(r.x - centre).max() < 1e-6


def test_callback_intermediate_result_form_and_stop():
    seen = []

    def callback(intermediate_result):
        seen.append((intermediate_result.nit, intermediate_result.fun, intermediate_result["nfev"]))
        return intermediate_result.nit >= 4

    r = ms.minimize(sphere, [(-5, 5)] * 3, callback=callback, seed=1)
    assert [s[0] for s in seen] == [1, 2, 3, 4]
    assert all(b[1] <= a[1] for a, b in zip(seen, seen[1:]))  # best so far
    assert r.stop_reason == "callback" and r.status == 2 and not r.success and r.nit == 4


def test_callback_old_xk_form_and_stop_iteration():
    xs = []

    def callback(xk):
        xs.append(xk.copy())
        if len(xs) == 3:
            raise StopIteration

    r = ms.minimize(sphere, [(-5, 5)] * 3, callback=callback, seed=1)
    assert len(xs) == 3 and xs[0].shape == (3,) and r.nit == 3 and r.stop_reason == "callback"


def lifted(x):
    return sphere(x) + 1.0


def test_tol_and_atol_stop_any_algorithm_on_convergence():
    budget = ms.minimize(lifted, [(-5, 5)] * 3, algorithm="de", maxfev=40_000, seed=1)
    assert budget.stop_reason == "max_evaluations" and not budget.success
    r = ms.minimize(lifted, [(-5, 5)] * 3, algorithm="de", maxfev=40_000, tol=0.01, seed=1)
    assert r.stop_reason == "convergence" and r.success and r.nfev < 40_000
    a = ms.minimize(sphere, [(-5, 5)] * 3, algorithm="de", maxfev=40_000, tol=0, atol=1e-3, seed=1)
    assert a.stop_reason == "convergence" and a.nfev < 40_000


def test_maxiter():
    r = ms.minimize(sphere, [(-5, 5)] * 3, maxiter=7, seed=1)
    assert r.nit == 7 and r.stop_reason == "max_iterations" and r.status == 1 and not r.success


def test_maxfev():
    r = ms.minimize(sphere, [(-5, 5)] * 3, maxfev=123, seed=1)
    assert r.nfev == 123 and r.stop_reason == "max_evaluations" and not r.success
    assert "before convergence" in r.message


def test_rng_as_a_number_and_as_a_generator():
    assert ms.minimize(sphere, [(-5, 5)] * 2, rng=5, maxiter=5) == ms.minimize(sphere, [(-5, 5)] * 2, seed=5,
                                                                                maxiter=5)
    a = ms.minimize(sphere, [(-5, 5)] * 2, rng=np.random.default_rng(9), maxiter=5)
    b = ms.minimize(sphere, [(-5, 5)] * 2, rng=np.random.default_rng(9), maxiter=5)
    assert a == b
    with pytest.raises(ConfigError, match="give the seed once"):
        ms.minimize(sphere, [(-5, 5)] * 2, rng=1, seed=1)


def test_x0_with_scalar_bounds_gives_the_dimension():
    r = ms.minimize(sphere, Bounds(-5, 5), x0=np.full(3, 0.25), maxiter=3, seed=1)
    assert r.x.shape == (3,)
    with pytest.raises(ConfigError, match="dimension open"):
        ms.minimize(sphere, Bounds(-5, 5))
    arrays = ms.minimize(sphere, Bounds([-5] * 4, [5] * 4), seed=1)
    assert arrays.x.shape == (4,) and arrays.fun < 1e-8


def test_workers_give_the_serial_result():
    serial = ms.minimize(sphere, [(-5, 5)] * 3, maxfev=300, seed=4)
    assert ms.minimize(sphere, [(-5, 5)] * 3, maxfev=300, seed=4, workers=2) == serial


def test_vectorized():
    r = ms.minimize(lambda X: np.sum(X * X, axis=1), [(-5, 5)] * 3, vectorized=True, seed=1)
    assert r.success and r.fun < 1e-8


def test_method_names_a_registered_algorithm():
    r = ms.minimize(sphere, [(-5, 5)] * 3, method="jade", maxiter=3, seed=1)
    assert r.algorithm == "jade"
    with pytest.raises(UnknownNameError, match="unknown algorithm 'Powell'"):
        ms.minimize(sphere, [(-5, 5)] * 3, method="Powell")
    with pytest.raises(ConfigError, match="give the algorithm once"):
        ms.minimize(sphere, [(-5, 5)] * 3, method="jade", algorithm="de")


def test_options_are_hyperparameters_and_budgets():
    r = ms.minimize(sphere, [(-5, 5)] * 3, method="pso", options={"population_size": 20, "maxiter": 5}, seed=1)
    assert r.params["population_size"] == 20 and r.nit == 5 and r.nfev == 20 * 6
    with pytest.raises(ConfigError, match="maxiter is given twice"):
        ms.minimize(sphere, [(-5, 5)] * 3, options={"maxiter": 5}, maxiter=6)


def test_constraints_with_the_default_algorithm():
    r = ms.minimize(lambda x: x[0] ** 2 + x[1] ** 2, [(-5, 5)] * 2,
                    constraints={"type": "ineq", "fun": lambda x: x[0] + x[1] - 1}, seed=2)
    assert r.algorithm == "jade" and r.feasible and r.success
    assert np.abs(r.x - 0.5).max() < 1e-6


@pytest.mark.parametrize("keyword", sorted(SCIPY_EQUIVALENTS))
def test_a_scipy_keyword_we_do_not_take_names_our_equivalent(keyword):
    with pytest.raises(ConfigError, match=f"'{keyword}' is scipy's; metaswarm's equivalent: "):
        ms.minimize(sphere, [(-5, 5)] * 2, maxiter=2, **{keyword: 1})


def test_a_scipy_de_script_runs_unchanged():
    """The keywords differential_evolution and metaswarm.minimize share, as a scipy user writes them."""
    calls = []
    kwargs = dict(args=(np.array([0.5, 0.5, 0.5]),), maxiter=1000, tol=0.01, atol=0, rng=3,
                  callback=lambda intermediate_result: calls.append(intermediate_result.nit) and None,
                  workers=1, x0=np.zeros(3), vectorized=False)
    shared = set(inspect.signature(differential_evolution).parameters) & set(kwargs)
    assert shared == set(kwargs)
    theirs = differential_evolution(shifted, [(-5, 5)] * 3, **kwargs)
    ours = ms.minimize(shifted, [(-5, 5)] * 3, **kwargs)
    assert ours.success and theirs.success and calls
    assert np.abs(ours.x - 0.5).max() < 1e-4 and np.abs(theirs.x - 0.5).max() < 1e-4


# ------------------------------------------------------------------------------ the Result
def test_result_is_dict_like_as_optimize_result():
    r = ms.minimize(sphere, [(-5, 5)] * 2, maxiter=5, seed=1)
    assert r.keys()[:7] == ["x", "fun", "nfev", "nit", "status", "success", "message"]
    assert r["x"] is r.x and r["fun"] == r.fun and r["best_cost"] == r.best_cost and "nfev" in r
    as_dict = dict(r)
    assert as_dict["nit"] == 5 and as_dict["success"] is False and set(as_dict) == set(r.keys())
    assert r.get("jac") is None and "jac" not in r and len(r) == len(r.keys())
    with pytest.raises(KeyError):
        r["jac"]  # noqa: B018


def test_success_follows_scipy():
    target = ms.minimize(sphere, [(-5, 5)] * 2, algorithm="pso", target=1e-3, maxfev=50_000, seed=1)
    assert target.stop_reason == "target_cost" and target.success and target.status == 0
    assert "Target cost reached" in target.message
    budget = ms.minimize(sphere, [(-5, 5)] * 2, algorithm="pso", maxfev=200, seed=1)
    assert not budget.success and budget.status == 1
