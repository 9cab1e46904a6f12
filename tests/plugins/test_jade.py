"""JADE (Zhang & Sanderson 2009): kernels, its parameter memory and archive as state, and the
published behaviour on bbob: faster than DE/rand/1/bin on unimodal functions, CR adapted
upward on non-separable ones."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import MaxIterations, termination
from metaswarm_de.jade import adapt, cauchy_F, skip_taken, update_archive


@settings(max_examples=50)
@given(st.integers(3, 40), st.integers(0, 2**32 - 1))
def test_skip_taken_draws_distinct_indices(m, seed):
    rng = np.random.default_rng(seed)
    n = m
    i = np.arange(n)
    r1 = skip_taken(rng.integers(0, m - 1, n), [i])
    r2 = skip_taken(rng.integers(0, m - 2, n), [i, r1])
    assert np.all((r1 != i) & (r2 != i) & (r2 != r1)) and r1.max() < m and r2.max() < m


def test_cauchy_F_is_in_0_1():
    F = cauchy_F(0.5, 10_000, np.random.default_rng(0))
    assert np.all((F > 0) & (F <= 1))
    assert 0.45 < np.median(F) < 0.55 and np.mean(F == 1.0) > 0.05  # heavy tail truncated at 1


def test_adapt_uses_arithmetic_and_lehmer_means():
    CR, F = np.array([0.2, 0.9, 0.4]), np.array([0.5, 1.0, 0.2])
    success = np.array([True, True, False])
    mu_cr, mu_f = adapt(0.5, 0.5, CR, F, success, 0.1)
    assert mu_cr == pytest.approx(0.9 * 0.5 + 0.1 * 0.55)
    assert mu_f == pytest.approx(0.9 * 0.5 + 0.1 * (0.25 + 1.0) / 1.5)
    assert adapt(0.3, 0.7, CR, F, np.zeros(3, bool), 0.1) == (0.3, 0.7)


def test_archive_keeps_its_capacity():
    rng = np.random.default_rng(1)
    archive, count = np.zeros((5, 2)), 0
    seen = []
    for _ in range(6):
        replaced = rng.random((3, 2))
        seen.append(replaced)
        archive, count = update_archive(archive, count, replaced, rng.random(count + 3))
        assert archive.shape == (5, 2) and count == min(5, 3 * len(seen))
    rows = {tuple(r) for r in np.concatenate(seen)}
    assert all(tuple(r) in rows for r in archive[:count])  # only former parents


def _fes_to_target(registry, algorithm, function, instance, dim=10, budget=100_000):
    p = registry.make_problem("bbob", function=function, instance=instance, dim=dim)
    opt = registry.make_algorithm(algorithm, population_size=50)
    r = opt.run(p, termination(evaluations=budget, target=p.optimum_cost + 1e-8), seed=instance)
    return (r.evaluations if r.best_cost <= p.optimum_cost + 1e-8 else np.inf), opt.state


@pytest.mark.parametrize("function", [1, 2])
def test_jade_converges_faster_than_de(registry, function):
    """The paper's main result on unimodal functions (Sec. V): fewer FEs than DE/rand/1/bin."""
    for instance in (1, 2):
        jade, _ = _fes_to_target(registry, "jade", function, instance)
        de, _ = _fes_to_target(registry, "de", function, instance)
        assert jade < 0.9 * de, (jade, de)


def test_memory_adapts_cr_to_separability(registry):
    """Separable functions keep CR moderate; rotated ones drive mu_CR toward 1."""
    _, separable = _fes_to_target(registry, "jade", 2, 1)
    _, rotated = _fes_to_target(registry, "jade", 10, 1)
    assert rotated.jade_mu_cr > 0.8 > 0.65 > separable.jade_mu_cr
    for state in (separable, rotated):
        assert 0.3 < state.jade_mu_f < 0.9
        assert state.jade_archive.shape == (50, 10) and 0 < state.jade_archive_count <= 50


def test_jade_is_deterministic_and_counts_budget(registry):
    p = registry.make_problem("bbob", function=15, instance=1, dim=3)
    a = registry.make_algorithm("jade").run(p, MaxIterations(30), seed=9)
    b = registry.make_algorithm("jade").run(p, MaxIterations(30), seed=9)
    assert a == b and a.evaluations == 100 * 31


def _textbook_trial(X, costs, pool, F, CR, p, u_pbest, u_r1, u_r2, u_cross, j_rand, lower, upper):
    """DE/current-to-pbest/1/bin of Zhang & Sanderson (2009), Eq. 6, one individual at a time."""
    n, d = X.shape
    ranked = sorted(range(n), key=lambda k: (costs[k], k))
    top = ranked[: max(1, round(p * n))]
    V = X.copy()
    for i in range(n):
        pbest = top[min(int(u_pbest[i] * len(top)), len(top) - 1)]
        others = [k for k in range(n) if k != i]
        r1 = others[min(int(u_r1[i] * len(others)), len(others) - 1)]
        rest = [k for k in range(pool.shape[0]) if k not in (i, r1)]
        r2 = rest[min(int(u_r2[i] * len(rest)), len(rest) - 1)]
        for j in range(d):
            if u_cross[i, j] < CR[i] or j == j_rand[i]:
                v = X[i, j] + F[i] * (X[pbest, j] - X[i, j]) + F[i] * (X[r1, j] - pool[r2, j])
                if v < lower[j]:
                    v = (lower[j] + X[i, j]) / 2
                elif v > upper[j]:
                    v = (upper[j] + X[i, j]) / 2
                V[i, j] = v
    return V


@settings(max_examples=40)
@given(n=st.integers(4, 12), d=st.integers(1, 5), n_archive=st.integers(0, 6), seed=st.integers(0, 2**32 - 1))
def test_the_trial_vectors_are_the_textbook_ones(n, d, n_archive, seed):
    from metaswarm_de.jade import jade_trial

    rng = np.random.default_rng(seed)
    lower, upper = -np.arange(1, d + 1, dtype=float), np.arange(1, d + 1, dtype=float) * 2
    X = lower + rng.random((n, d)) * (upper - lower)
    costs = rng.integers(0, 4, n).astype(float)  # ties: the first of equal costs ranks first
    archive = np.full((8, d), np.nan)
    archive[:n_archive] = lower + rng.random((n_archive, d)) * (upper - lower)
    F, CR = rng.uniform(0.3, 1.0, n), rng.random(n)
    u_pbest, u_r1, u_r2, u_cross = rng.random(n), rng.random(n), rng.random(n), rng.random((n, d))
    j_rand = rng.integers(0, d, n)
    V = jade_trial(X, costs, archive, n_archive, F, CR, 0.3, u_pbest, u_r1, u_r2, u_cross, j_rand, lower, upper, True)
    pool = np.concatenate([X, archive[:n_archive]])
    expected = _textbook_trial(X, costs, pool, F, CR, 0.3, u_pbest, u_r1, u_r2, u_cross, j_rand, lower, upper)
    np.testing.assert_allclose(V, expected, rtol=0, atol=1e-12)
    assert np.all((V >= lower) & (V <= upper))


def test_cauchy_F_draws_the_location_scale_formula_and_redraws_the_rejected():
    u = np.random.default_rng(3).random(64)
    F = cauchy_F(0.2, 64, np.random.default_rng(3))
    raw = 0.2 + 0.1 * np.tan(np.pi * (u - 0.5))
    kept = raw > 0
    assert 0 < (~kept).sum() < 64  # some are redrawn at this location
    np.testing.assert_array_equal(F[kept], np.minimum(raw[kept], 1.0))
    # the redraws come next from the same generator, in order, with the same formula
    rng = np.random.default_rng(3)
    rng.random(64)
    again = 0.2 + 0.1 * np.tan(np.pi * (rng.random(int((~kept).sum())) - 0.5))
    first = again > 0
    np.testing.assert_array_equal(F[~kept][first], np.minimum(again[first], 1.0))


def test_the_trial_step_draws_cr_in_0_1_around_its_memory():
    from metaswarm.testing import example_state
    from metaswarm_de.jade import JadeTrial

    op = JadeTrial()
    state, ctx = example_state(op, n=200, d=3, seed=1)
    state.update({"jade_mu_cr": 0.05})
    out = op.step(state, ctx)
    CR = out["jade_CR"]
    assert np.all((CR >= 0) & (CR <= 1)) and np.mean(CR == 0.0) > 0.2  # clipped at 0, not below
    assert abs(np.median(CR) - 0.05) < 0.03


def test_jade_has_no_velocities_and_its_trial_step_draws_in_a_fixed_order(registry):
    """JADE starts from a plain uniform population (no velocities); a trial step draws F, CR,
    four uniform rows (pbest, r1, r2, the forced component) and the crossover matrix, in order."""
    from metaswarm.testing import ShiftedSphere, example_state
    from metaswarm_de.jade import JadeTrial, jade_trial

    opt = registry.make_algorithm("jade", population_size=12)
    opt.start(ShiftedSphere(3), MaxIterations(2), seed=4)
    opt.ask()
    assert "V" not in opt.state
    op = JadeTrial()
    state, ctx = example_state(op, n=12, d=3, seed=5)
    state.update({"jade_mu_cr": 0.4, "jade_mu_f": 0.6})
    out = op.step(state, ctx)
    rng = example_state(op, n=12, d=3, seed=5)[1].rng  # where ctx's generator stood before the step
    F = cauchy_F(0.6, 12, rng)
    CR = np.clip(0.4 + 0.1 * rng.standard_normal(12), 0.0, 1.0)
    u = rng.random((4, 12))
    j_rand = np.minimum((u[3] * 3).astype(np.intp), 2)
    V = jade_trial(state.X, state.costs, state.jade_archive, state.jade_archive_count, F, CR, 0.05, u[0], u[1], u[2],
                   rng.random((12, 3)), j_rand, ctx.lower, ctx.upper, True)
    assert np.array_equal(out["jade_F"], F) and np.array_equal(out["jade_CR"], CR) and np.array_equal(out["X"], V)
