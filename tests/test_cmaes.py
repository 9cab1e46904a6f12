"""CMA-ES: the strategy parameters, what the covariance learns, IPOP restarts, state kept in the
swarm state, and runtimes on bbob against pycma (the reference implementation)."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import FunctionProblem, MaxEvaluations, MaxIterations, get_registry, termination
from metaswarm_cmaes.kernels import default_population_size, sample, strategy
from metaswarm_cmaes.operators import OPERATORS


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 400), st.integers(1, 60))
def test_strategy_parameters(lam, d):
    s = strategy(lam, d)
    w = s.weights
    assert w.shape == (lam,) and np.all(np.diff(w) <= 1e-15)  # better offspring weigh more
    assert w[: s.mu].sum() == pytest.approx(1.0) and np.all(w[: s.mu] > 0)
    assert 1 <= s.mu_eff <= s.mu + 1e-9
    assert 0 < s.c_sigma < 1 and s.d_sigma >= 1 and 0 < s.c_c <= 1
    assert s.c_1 > 0 and s.c_mu >= 0 and s.c_1 + s.c_mu <= 1 + 1e-12
    if lam >= 4 and d >= 2:  # active CMA: negative weights no more than positive definiteness allows
        assert w[w < 0].sum() >= -(1 - s.c_1 - s.c_mu) / (d * s.c_mu) - 1e-12


def test_default_population_size():
    assert [default_population_size(d) for d in (2, 5, 10, 20, 40)] == [6, 8, 10, 12, 15]


def test_sample_has_the_distribution():
    rng = np.random.default_rng(0)
    d = 3
    A = rng.standard_normal((d, d))
    C = A @ A.T + np.eye(d)
    evals, B = np.linalg.eigh(C)
    X = sample(np.ones(d), 0.5, B, np.sqrt(evals), rng.standard_normal((200_000, d)))
    assert np.allclose(X.mean(axis=0), 1.0, atol=0.01)
    assert np.allclose(np.cov(X.T), 0.25 * C, rtol=0.03, atol=0.01)


def test_covariance_learns_the_inverse_hessian():
    """On a convex quadratic, C approaches the inverse Hessian (up to scale): Hansen (2016), Sec. 3."""
    d = 4
    h = 10.0 ** np.arange(d)  # Hessian diag(1, 10, 100, 1000)
    problem = FunctionProblem(lambda X: (X**2 * h).sum(axis=1), lower=[-5.0] * d, upper=[5.0] * d)
    opt = get_registry().make_algorithm("cmaes", restarts="none")
    opt.run(problem, MaxIterations(300), seed=3)
    C = opt.state.cma_C
    root = np.sqrt(h)
    eigenvalues = np.linalg.eigvalsh(root[:, None] * C * root[None, :])  # spectrum of H^1/2 C H^1/2
    assert eigenvalues.max() / eigenvalues.min() < 5  # 1000 with C = I


def test_ipop_restarts_double_the_population(registry):
    p = registry.make_problem("bbob", function=15, instance=1, dim=2)  # Rastrigin: local optima
    opt = registry.make_algorithm("cmaes")
    r = opt.run(p, MaxEvaluations(6000), seed=1)
    st_ = opt.state
    assert st_.cma_restarts >= 2
    assert st_.cma_lambda == math.ceil(6 * 2 ** st_.cma_restarts) or st_.cma_lambda == 6 * 2 ** st_.cma_restarts
    assert st_.cma_stop in {"tolfun", "tolfunhist", "tolflatfitness", "tolx", "conditioncov", "noeffectaxis",
                            "noeffectcoord"}
    assert r.evaluations == 6000
    none = registry.make_algorithm("cmaes", restarts="none")
    none.run(p, MaxEvaluations(6000), seed=1)
    assert "cma_restarts" in none.state and none.state.cma_restarts == 0


def test_operators_keep_no_state():
    """Everything a run needs lives in the swarm state: an operator holds only its hyperparameters."""
    opt = get_registry().make_algorithm("cmaes")
    ops = list(opt.init.operators) + list(opt.schedule.operators)
    assert set(OPERATORS) <= {type(o) for o in ops}  # every CMA-ES operator takes part
    before = [pickle.dumps(o) for o in ops]
    problem = FunctionProblem(lambda X: (X**2).sum(axis=1), lower=[-5.0] * 3, upper=[5.0] * 3)
    opt.run(problem, MaxIterations(50), seed=1)
    assert all(set(vars(o)) == {"params"} for o in ops)
    assert [pickle.dumps(o) for o in ops] == before


def test_ask_tell_mid_run_state_is_the_distribution(registry):
    p = FunctionProblem(lambda X: (X**2).sum(axis=1), lower=[-5.0] * 5, upper=[5.0] * 5)
    opt = registry.make_algorithm("cmaes", population_size=9)
    opt.start(p, MaxIterations(30), seed=4)
    X = opt.ask()
    assert X.shape == (9, 5)
    state = opt.state
    assert state.cma_C.shape == (5, 5) and state.cma_sigma == pytest.approx(2.0)
    assert np.allclose(state.cma_B @ np.diag(state.cma_D**2) @ state.cma_B.T, state.cma_C)


@pytest.mark.parametrize("function", [1, 10])
def test_runtime_matches_pycma_on_bbob_d10(registry, function):
    """Median FEs to f_opt + 1e-8 at d = 10 within the noise of pycma's (5 instances each)."""
    pytest.importorskip("cma")
    from metaswarm.experiments.stats import rank_sum
    from metaswarm_cmaes.reference import pycma_runtime

    ours, ref = [], []
    for i in range(1, 6):
        p = registry.make_problem("bbob", function=function, instance=i, dim=10)
        target = p.optimum_cost + 1e-8
        r = registry.make_algorithm("cmaes").run(p, termination(evaluations=20_000, target=target), seed=i)
        assert r.best_cost <= target
        ours.append(r.evaluations)
        fe, ok = pycma_runtime(p, target, 20_000, seed=i)
        assert ok
        ref.append(fe)
    ratio = np.median(ours) / np.median(ref)
    assert 0.8 < ratio < 1.25, (ours, ref)
    assert rank_sum(ours, ref) > 0.005, (ours, ref)
