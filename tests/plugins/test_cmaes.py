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
@given(st.integers(1, 400), st.integers(1, 60), st.sampled_from(["pycma", "tutorial"]))
def test_strategy_parameters(lam, d, reading):
    s = strategy(lam, d, reading)
    w = s.weights
    assert w.shape == (lam,) and np.all(np.diff(w) <= 1e-15)  # better offspring weigh more
    assert w[: s.mu].sum() == pytest.approx(1.0) and np.all(w[: s.mu] > 0)
    assert 1 <= s.mu_eff <= s.mu + 1e-9
    assert 0 < s.c_sigma < 1 and s.d_sigma >= 1 and 0 < s.c_c <= 1
    assert s.c_1 > 0 and s.c_mu >= 0 and s.c_1 + s.c_mu <= 1 + 1e-12
    if lam >= 4 and d >= 2:  # active CMA: negative weights no more than positive definiteness allows
        assert w[w < 0].sum() >= -(1 - s.c_1 - s.c_mu) / (d * s.c_mu) - 1e-12


@pytest.mark.parametrize("d, lam", [(2, 6), (5, 8), (10, 10), (10, 40), (3, 200), (20, 1280), (40, 15)])
def test_the_pycma_reading_is_pycmas_strategy_parameters(d, lam):
    cma = pytest.importorskip("cma")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        es = cma.CMAEvolutionStrategy(np.zeros(d), 1.0, {"popsize": lam, "verbose": -9})
    s, tutorial = strategy(lam, d, "pycma"), strategy(lam, d, "tutorial")
    expected = (es.adapt_sigma.cs, es.adapt_sigma.damps, es.sp.cc, es.sp.c1, es.sp.cmu, es.sp.weights.mueff)
    assert (s.c_sigma, s.d_sigma, s.c_c, s.c_1, s.c_mu, s.mu_eff) == pytest.approx(expected, rel=1e-12)
    assert np.allclose(s.weights, np.asarray(es.sp.weights), rtol=1e-12, atol=1e-15)
    assert (tutorial.c_sigma, tutorial.c_mu, tutorial.h_sigma_limit) != (s.c_sigma, s.c_mu, s.h_sigma_limit)
    with pytest.raises(ValueError, match="choose one of pycma, tutorial"):
        strategy(lam, d, "cma")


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
    assert st_.cma_stop in {"tolfun", "tolfunhist", "tolflatfitness", "tolx", "tolfacupx", "tolupsigma",
                            "conditioncov", "noeffectaxis", "noeffectcoord", "tolstagnation", "tolxstagnation"}
    assert r.evaluations == 6000
    # the first run's lambda is population_size (cma_start's); each restart doubles the state's lambda
    nine = registry.make_algorithm("cmaes", population_size=9)
    nine.run(p, MaxEvaluations(6000), seed=1)
    assert nine.state.cma_restarts >= 2 and nine.state.cma_lambda == 9 * 2**nine.state.cma_restarts
    none = registry.make_algorithm("cmaes", restarts="none")
    none.run(p, MaxEvaluations(6000), seed=1)
    assert "cma_restarts" in none.state and none.state.cma_restarts == 0


def test_operators_keep_no_state():
    """Everything a run needs lives in the swarm state: an operator holds only its hyperparameters."""
    taking_part = set()
    for boundary in ("transform", "penalty"):
        opt = get_registry().make_algorithm("cmaes", boundary=boundary)
        ops = list(opt.init.operators) + list(opt.schedule.operators)
        taking_part |= {type(o) for o in ops}
        before = [pickle.dumps(o) for o in ops]
        problem = FunctionProblem(lambda X: ((X - 4.9) ** 2).sum(axis=1), lower=[-5.0] * 3, upper=[5.0] * 3)
        opt.run(problem, MaxIterations(50), seed=1)
        assert all(set(vars(o)) == {"params"} for o in ops)
        assert [pickle.dumps(o) for o in ops] == before
    assert set(OPERATORS) <= taking_part  # every CMA-ES operator takes part in one of the two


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
    """Median FEs to f_opt + 1e-8 at d = 10 within the noise of pycma's in the same box (5 instances each)."""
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


@pytest.mark.parametrize("d, lam", [(2, 6), (5, 8), (10, 20)])
def test_the_update_follows_pycmas_generation_by_generation(d, lam):
    """pycma's offspring and costs (Rastrigin, unbounded) fed to the kernels: the mean is pycma's, and
    σ and C stay within a few per mille of pycma's (which starts from a C perturbed by 1e-4)."""
    cma = pytest.importorskip("cma")
    import warnings

    from metaswarm_cmaes import kernels

    def rastrigin(X):
        return 10 * d + (X**2 - 10 * np.cos(2 * np.pi * X)).sum(axis=1)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        es = cma.CMAEvolutionStrategy(np.full(d, 3.0), 2.0, {"popsize": lam, "verbose": -9, "seed": 5})
    s = kernels.strategy(lam, d)
    mean, sigma, C, B, D = es.mean.copy(), es.sigma, np.eye(d), np.eye(d), np.ones(d)
    p_sigma, p_c, sigmas = np.zeros(d), np.zeros(d), []
    for generation in range(1, 61):
        X = np.asarray(es.ask())
        costs = rastrigin(X)
        es.tell(list(X), costs.tolist())
        mean, y, y_w = kernels.recombine(X, None, kernels.rank_offspring(costs), mean, sigma, B, D, s)
        p_sigma, sigma = kernels.step_size(p_sigma, sigma, B, D, y_w, s, max_log_change=1.0)
        C, B, D, p_c = kernels.covariance(C, B, D, p_c, p_sigma, y, y_w, generation, s)
        assert np.allclose(mean, es.mean, rtol=1e-9, atol=1e-12 * es.sigma)
        assert sigma == pytest.approx(es.sigma, rel=0.01)
        assert np.abs(C - es.C).max() < 0.02 * np.abs(es.C).max()
        sigmas.append(sigma)
    assert max(sigmas) / min(sigmas) > 1.5  # σ adapted: the comparison is not of a standing distribution


def test_a_run_on_katsuura_is_its_kernels_generation_by_generation(registry):
    """A run of ``cmaes`` in the box (bbob f23, d = 2, restarts off), its own offspring and costs
    replayed through the kernels: the same mean, σ (with the ``max_std`` bound), paths and C, to
    the last bit, for 200 generations."""
    from metaswarm_cmaes import kernels

    problem = registry.make_problem("bbob", function=23, instance=1, dim=2)
    width = np.asarray(problem.upper) - np.asarray(problem.lower)
    opt = registry.make_algorithm("cmaes", restarts="none")
    opt.start(problem, MaxIterations(10**6), seed=50_001)
    s = strategy(opt.state.cma_lambda, 2)
    bounded = 0
    for generation in range(1, 201):
        st = opt.state
        before = {k: np.copy(getattr(st, k)) for k in ("cma_offspring", "cma_mean", "cma_C", "cma_B", "cma_D",
                                                         "cma_p_sigma", "cma_p_c")}
        sigma = float(st.cma_sigma)
        costs = problem.evaluate(opt.ask())
        opt.tell(costs)
        mean, y, y_w = kernels.recombine(before["cma_offspring"], None, kernels.rank_offspring(costs),
                                         before["cma_mean"], sigma, before["cma_B"], before["cma_D"], s)
        limit = kernels.largest_sigma(before["cma_C"], width, 1 / 3)
        p_sigma, new_sigma = kernels.step_size(before["cma_p_sigma"], sigma, before["cma_B"], before["cma_D"], y_w,
                                               s, max_log_change=1.0, max_sigma=limit)
        bounded += new_sigma == limit
        C, B, D, p_c = kernels.covariance(before["cma_C"], before["cma_B"], before["cma_D"], before["cma_p_c"],
                                          p_sigma, y, y_w, generation, s)
        st = opt.state
        assert st.cma_sigma == new_sigma and np.array_equal(st.cma_mean, mean)
        assert np.array_equal(st.cma_C, C) and np.array_equal(st.cma_p_sigma, p_sigma) and np.array_equal(st.cma_p_c, p_c)
    assert bounded > 0 and opt.state.cma_sigma < 1e-3  # the bound acted, and the run converged


def _restart_reason(**changes):
    from metaswarm_cmaes.restarts import should_restart

    d = 3
    base = dict(costs=np.array([1.0, 2.0, 3.0, 4.0]), recent_best=(1.0, 5.0), mean=np.full(d, 1.0), sigma=0.5,
                sigma0=0.5, C=np.eye(d), B=np.eye(d), D=np.ones(d), p_c=np.zeros(d), generation=0,
                flat_generations=0, tol_fun=1e-11, tol_fun_hist=1e-12, tol_x=1e-11, max_condition=1e14, tol_flat=10)
    base.update(changes)
    costs, recent = base.pop("costs"), base.pop("recent_best")
    return should_restart(costs, recent, *(base.pop(k) for k in ("mean", "sigma", "sigma0", "C", "B", "D", "p_c",
                                                                  "generation", "flat_generations")), **base)


def test_each_restart_criterion_fires_on_its_own_condition():
    d = 3
    assert _restart_reason() is None
    assert _restart_reason(costs=np.full(4, np.nan)) is None
    # tolfun, as pycma's, from the first generation on: the costs and the recent best ones within 1e-11
    assert _restart_reason(costs=np.ones(4), recent_best=(1.0,)) == "tolfun"
    assert _restart_reason(costs=np.ones(4), recent_best=(1.0 + 1e-10, 1.0)) is None
    # tolfunhist: at least 10 recent best costs within 1e-12, of the last floor(10 + 30·3/4) = 32
    spread_costs = np.array([1.0, 9.0, 9.0, 9.0])
    assert _restart_reason(costs=spread_costs, recent_best=(1.0,) * 9) is None
    assert _restart_reason(costs=spread_costs, recent_best=(1.0,) * 10) == "tolfunhist"
    assert _restart_reason(costs=spread_costs, recent_best=(5.0,) + (1.0,) * 31) is None
    assert _restart_reason(costs=spread_costs, recent_best=(5.0,) + (1.0,) * 32) == "tolfunhist"
    assert _restart_reason(flat_generations=11) == "tolflatfitness" and _restart_reason(flat_generations=10) is None
    # tolx: sigma times the larger of sqrt(C_ii) and |p_c,i|, in every coordinate
    assert _restart_reason(sigma=1e-12, sigma0=0.5) == "tolx"
    assert _restart_reason(sigma=1e-12, sigma0=0.5, p_c=np.array([0.0, 0.0, 1e3])) is None
    assert _restart_reason(sigma=1e-12, sigma0=0.5, C=np.diag([1.0, 1.0, 1e6]), D=np.array([1.0, 1.0, 1e3])) is None
    assert _restart_reason(D=np.array([1.0, 1.0, 1e8])) == "conditioncov"
    # a step of 0.1 sigma along the principal axis of this generation leaves the mean unchanged
    tiny = 1e-18
    # (a tol_x of 1e-300 keeps tolx out of the way)
    assert _restart_reason(mean=np.full(d, 1e3), sigma=tiny, sigma0=tiny, tol_x=1e-300) == "noeffectaxis"
    axis_only = np.array([1e-8, 1.0, 1.0])  # only axis 0 is short: it matters in generation 0, not 1
    C = np.diag(axis_only**2)
    assert _restart_reason(mean=np.full(d, 1e3), sigma=1e-6, C=C, D=axis_only) in ("noeffectaxis", "conditioncov")
    assert _restart_reason(mean=np.full(d, 1e3), sigma=1e-6, C=C, D=axis_only, max_condition=1e20) == "noeffectaxis"
    assert _restart_reason(mean=np.full(d, 1e3), sigma=1e-6, C=C, D=axis_only, max_condition=1e20,
                           generation=1) == "noeffectcoord"
    # noeffectcoord: one coordinate whose step of 0.2 sigma sqrt(C_ii) is lost in the mean
    assert _restart_reason(mean=np.array([1e3, 1.0, 1.0]), sigma=1e-14, sigma0=1e-14, generation=1,
                           tol_x=1e-300) == "noeffectcoord"


def test_tolx_is_in_the_problems_units_by_default_as_pycmas():
    """pycma's tolx compares each step with 1e-11 itself; the reading relative to σ₀ with 1e-11 · σ₀."""
    from metaswarm_cmaes import CmaRestartParams

    assert (CmaRestartParams().tol_x, CmaRestartParams().tol_x_sigma0) == (1e-11, 0.0)
    # sigma0 = 2 as on bbob's [-5, 5]: steps of 1.5e-11 are above pycma's 1e-11, below 1e-11 * sigma0
    assert _restart_reason(sigma=1.5e-11, sigma0=2.0) is None
    assert _restart_reason(sigma=0.9e-11, sigma0=2.0) == "tolx"
    assert _restart_reason(sigma=1.5e-11, sigma0=2.0, tol_x=1e-300, tol_x_sigma0=1e-11) == "tolx"
    assert _restart_reason(sigma=1.5e-11, sigma0=0.5, tol_x=1e-300, tol_x_sigma0=1e-11) is None


def _first_run_on_a_kink(registry, **params):
    """The generations and the ending criterion of the first local run of ``cmaes`` on
    ``10⁶ ||x − c||`` in [-5, 5]² (σ₀ = 2): a kink, as bbob's Katsuura near its optimum, whose
    costs keep a range far above tol_fun while the steps shrink to tolx."""
    centre = np.array([1.3, -0.7])
    problem = FunctionProblem(lambda X: 1e6 * np.sqrt(((X - centre) ** 2).sum(axis=1)), lower=[-5.0] * 2,
                              upper=[5.0] * 2)
    opt = registry.make_algorithm("cmaes", **params)
    opt.start(problem, MaxIterations(5000), seed=4)
    while opt.state.cma_restarts == 0 and not opt.done:
        generation = opt.state.cma_generation
        opt.tell(problem.evaluate(opt.ask()))
    return generation, opt.state.cma_stop


def test_a_local_run_ends_on_tolx_where_pycmas_would(registry):
    """With tol_x in the problem's units (the default) a run goes on until its steps are below
    1e-11, the same run as with the threshold 0.5e-11 · σ₀; with 1e-11 · σ₀ it ends sooner (on bbob f23 at d = 2 that last stretch decides about one run in twenty, docs/cmaes.md)."""
    absolute = _first_run_on_a_kink(registry)
    assert absolute[1] == "tolx"
    assert _first_run_on_a_kink(registry, tol_x=1e-300, tol_x_sigma0=0.5e-11) == absolute
    relative = _first_run_on_a_kink(registry, tol_x=1e-300, tol_x_sigma0=1e-11)
    assert relative[1] == "tolx" and relative[0] < absolute[0]


def test_tolfacupx_fires_when_a_coordinate_s_deviation_outgrows_sigma0():
    # sigma * sqrt(C_ii) against tol_fac_up_x * sigma0 = 1e3 * 0.5
    assert _restart_reason(sigma=600.0, tol_fac_up_x=1e3) == "tolfacupx"
    assert _restart_reason(sigma=400.0, tol_fac_up_x=1e3) is None
    assert _restart_reason(sigma=0.5, C=np.diag([1.0, 1.0, 4e6]), D=np.array([1.0, 1.0, 2e3]),
                           tol_fac_up_x=1e3) == "tolfacupx"


def test_tolupsigma_fires_when_sigma_creeps_up_while_the_covariance_shrinks():
    # sigma / (sigma0 * max sqrt(eig C)) against 1e20; p_c keeps tolx away, a zero mean noeffectaxis
    d = 3
    creeping = dict(mean=np.zeros(d), sigma=1.0, sigma0=1.0, p_c=np.ones(d), tol_up_sigma=1e20)
    assert _restart_reason(**creeping, C=np.eye(d) * 1e-42, D=np.full(d, 1e-21)) == "tolupsigma"
    assert _restart_reason(**creeping, C=np.eye(d) * 1e-38, D=np.full(d, 1e-19)) is None
    assert _restart_reason(**{**creeping, "sigma": 100.0}, C=np.eye(d) * 1e-38, D=np.full(d, 1e-19)) == "tolupsigma"


def _records(values):
    return np.asarray(values, dtype=float)


def test_tolstagnation_fires_when_neither_median_nor_best_improves_over_the_last_fifth():
    from metaswarm_cmaes.restarts import stagnated, stagnation_window

    d, lam = 2, 6
    window = stagnation_window(d, lam, 1.0)
    assert window == int(100 + 100 * 2**1.5 / 6) == 147
    n = 150  # records of every 5th generation: 750 generations
    flat = _records([1.0] * n)
    improving = _records(np.linspace(2.0, 1.0, n))  # oldest first
    args = dict(generation=5 * n, since_best=5 * n - 10, lam=lam, d=d, window=window)
    assert stagnated(flat, flat, **args)
    assert not stagnated(improving, improving, **args)
    assert not stagnated(flat, improving, **args) and not stagnated(improving, flat, **args)  # both must stall
    assert not stagnated(flat, flat, **{**args, "since_best": 70})  # best found within window / 2 = 73.5
    assert stagnated(flat, flat, **{**args, "since_best": 74})
    assert not stagnated(flat[:100], flat[:100], **{**args, "generation": 500})  # at least 101 records
    assert stagnated(flat[:101], flat[:101], **{**args, "generation": 505})
    assert not stagnated(flat, flat, **{**args, "window": 0.0})  # tol_stagnation_factor = 0: off
    # the newest l = 15 records against the 15 before them: an improvement before those does not count
    assert stagnated(_records([5.0] * 50 + [1.0] * 100), flat, **args)
    assert stagnated(_records([1.0] * 120 + [0.5] * 30), flat, **args)
    assert not stagnated(_records([1.0] * 135 + [0.5] * 15), flat, **args)
    assert not stagnated(flat, _records([1.0] * 140 + [0.5] * 10), **args)


@settings(max_examples=60, deadline=None)
@given(st.integers(101, 600), st.integers(2, 20), st.integers(2, 200), st.floats(0.1, 10.0),
       st.floats(1e-6, 1e3), st.booleans())
def test_tolstagnation_needs_both_histories_to_stall(n, d, lam, factor, drop, stall_best):
    from metaswarm_cmaes.restarts import stagnated, stagnation_window

    window = stagnation_window(d, lam, factor)
    generation = max(5 * n, int(d * (5 + 100 / lam)) + 1, int(window / 10) + 1)
    args = dict(generation=generation, since_best=generation, lam=lam, d=d, window=window)
    span = int(max(window / 10, n / 10))
    if 2 * span >= n:
        assert not stagnated((1.0,) * n, (1.0,) * n, **args)
        return
    improving = tuple(1.0 + drop * (n - i) for i in range(n))  # every record better than the one before
    stalled = (1.0,) * n
    assert stagnated(stalled, stalled, **args)
    assert not stagnated(*((stalled, improving) if stall_best else (improving, stalled)), **args)
    assert not stagnated(stalled, stalled, **{**args, "since_best": int(window / 2)})


def test_tolxstagnation_fires_when_the_mean_stays_put_for_20_plus_a_tenth_of_the_run():
    from metaswarm_cmaes.restarts import mean_stalled

    def first_stall(step, tolerance=1e-9, generations=200):
        anchor, since, mean = np.zeros(2), 0, np.zeros(2)
        for g in range(1, generations):
            mean = mean + step
            anchor, since, stalled = mean_stalled(anchor, since, mean, g, tolerance)
            if stalled:
                return g
        return None

    assert first_stall(np.zeros(2)) == 23  # g - 0 > 20 + 0.1 g from g = 23 on
    assert first_stall(np.array([1e-11, 0.0])) == 23  # 2.2e-10 in 22 generations: within 1e-9
    assert first_stall(np.array([1e-8, 0.0])) is None  # every step is farther than 1e-9: the anchor follows
    assert first_stall(np.zeros(2), tolerance=0.0) is None


@pytest.mark.parametrize("d, lam", [(2, 6), (5, 8), (10, 40)])
def test_the_restart_criteria_defaults_are_pycmas(d, lam):
    cma = pytest.importorskip("cma")
    import warnings

    from metaswarm_cmaes import CmaRestartParams
    from metaswarm_cmaes.restarts import history_length, stagnation_window

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        es = cma.CMAEvolutionStrategy(np.zeros(d), 1.0, {"popsize": lam, "verbose": -9})
    p = CmaRestartParams()
    assert stagnation_window(d, lam, p.tol_stagnation_factor) == es.opts["tolstagnation"]
    assert (p.tol_fun, p.tol_fun_hist, p.tol_fac_up_x, p.tol_up_sigma, p.max_condition, p.tol_flat) == (
        es.opts["tolfun"], es.opts["tolfunhist"], es.opts["tolfacupx"], es.opts["tolupsigma"],
        es.opts["tolconditioncov"], es.opts["tolflatfitness"])
    assert p.tol_x_stagnation == es.opts["tolxstagnation"][0]
    for _ in range(40):  # pycma's short history of best costs settles at history_length entries
        X = es.ask()
        es.tell(X, [float(np.sum(np.square(x))) + 1.0 for x in X])
    assert len(es.fit.hist) == history_length(d, lam)


def _first_restart_on_noise(registry, generations=2000, **params):
    """Drive ``cmaes`` by ask/tell with i.i.d. uniform costs (a random ranking: σ wanders, the median
    never improves) until its first restart: the criterion that ended the run and its generations."""
    noise = np.random.default_rng(11)
    opt = registry.make_algorithm("cmaes", **params)
    opt.start(FunctionProblem(lambda X: (X**2).sum(axis=1), lower=[-5.0] * 2, upper=[5.0] * 2),
              MaxIterations(generations), seed=3)
    while opt.state.cma_restarts == 0 and not opt.done:
        generation = opt.state.cma_generation
        opt.tell(noise.random(opt.ask().shape[0]))
    return opt.state.cma_stop, generation


def test_a_run_on_pure_noise_restarts_on_tolstagnation_and_not_without_it(registry):
    stop, generations = _first_restart_on_noise(registry)
    assert stop == "tolstagnation" and generations > 505  # at least 101 records of every 5th generation
    stop, generations = _first_restart_on_noise(registry, tol_stagnation_factor=0)
    assert stop != "tolstagnation" and generations > 505
