"""The four constraint-handling methods (spec C5–C8) and their selection by name."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from metaswarm import get_registry
from metaswarm.base.errors import ConfigError, UnknownNameError
from metaswarm.constraints import Epsilon, Feasibility, Penalty, StochasticRanking
from metaswarm.constraints.methods import EpsilonParams, EpsilonRule, FeasibilityRule, PenaltyRule

costs_st = st.integers(2, 30).flatmap(lambda n: st.tuples(
    arrays(float, n, elements=st.floats(-1e3, 1e3)),
    arrays(float, n, elements=st.one_of(st.just(0.0), st.floats(1e-6, 1e3)))))


class Constrained:
    n_ieq, n_eq = 1, 0


@given(costs_st)
def test_feasibility_order_puts_every_feasible_row_first_by_cost_then_by_violation(rows):
    f, v = rows
    order = FeasibilityRule().order(f, v)
    feasible = v[order] <= 0
    k = int(feasible.sum())
    assert feasible[:k].all() and not feasible[k:].any()
    assert np.all(np.diff(f[order][:k]) >= 0)
    assert np.all(np.diff(v[order][k:]) >= 0)


@given(costs_st)
def test_feasibility_better_is_strict_and_agrees_with_the_order(rows):
    f, v = rows
    rule = FeasibilityRule()
    assert not rule.better(f, v, f, v).any()
    order = rule.order(f, v)
    assert not rule.better(f[order[1:]], v[order[1:]], f[order[:-1]], v[order[:-1]]).any()
    assert rule.best(f, v) == order[0]


@given(costs_st, st.floats(0, 10), st.floats(0.1, 1e3))
def test_penalty_fitness_is_f_plus_P_for_an_infeasible_row_plus_v(rows, factor, scale):
    f, v = rows
    rule = Penalty(factor=factor).rule(Constrained(), np.random.default_rng(0))
    assert isinstance(rule, PenaltyRule)
    assert np.array_equal(rule.fitness(f, v), f + factor * (v > 0) + v)


def test_penalty_takes_the_problems_factor_unless_given():
    class UcavLike(Constrained):
        penalty_factor = 5.0

    rng = np.random.default_rng(0)
    assert Penalty().rule(UcavLike(), rng).factor == 5.0
    assert Penalty().rule(Constrained(), rng).factor == 1.0
    assert Penalty(factor=2.5).rule(UcavLike(), rng).factor == 2.5


@given(st.integers(5, 60), st.integers(10, 400), st.floats(0.5, 10))
def test_epsilon_level_schedule(n, planned, cp):
    v = np.linspace(0.0, 9.0, n)[::-1].copy()
    rule = EpsilonRule(EpsilonParams(cp=cp))
    rule.start(v, planned)
    theta = min(n - 1, int(0.2 * n))
    assert rule.epsilon0 == np.sort(v)[theta]
    control = max(1, round(0.2 * planned))
    assert rule.control == control
    levels = []
    for t in range(1, control + 3):
        rule.advance(t)
        levels.append(rule.level)
        expected = rule.epsilon0 * (1 - t / control) ** cp if t < control else 0.0
        assert rule.level == pytest.approx(expected)
    assert all(a >= b for a, b in zip(levels, levels[1:])) and levels[-1] == 0.0


def test_epsilon_compares_by_cost_within_the_level_and_by_violation_beyond():
    rule = EpsilonRule(EpsilonParams())
    rule.level = 0.5
    assert rule.better(1.0, 0.4, 2.0, 0.0)  # both within ε: by cost
    assert not rule.better(1.0, 0.6, 2.0, 0.0)  # a beyond ε: by violation
    assert rule.better(9.0, 0.7, 1.0, 0.8)  # both beyond: by violation
    state = rule.state()
    other = EpsilonRule(EpsilonParams())
    other.restore(state)
    assert other.state() == state


@given(costs_st, st.integers(0, 2**31))
def test_stochastic_ranking_with_probability_zero_is_the_feasibility_order_on_violation(rows, seed):
    f, v = rows
    rule = StochasticRanking(probability=0.0).rule(Constrained(), np.random.default_rng(seed))
    order = rule.order(f, v)
    ranked_v = v[order]
    feasible = ranked_v <= 0
    k = int(feasible.sum())
    assert feasible[:k].all() and np.all(np.diff(ranked_v[k:]) >= 0)
    assert np.all(np.diff(f[order][:k]) >= 0)


@given(arrays(float, st.integers(1, 30), elements=st.floats(-1e3, 1e3)), st.floats(0, 1), st.integers(0, 2**31))
def test_stochastic_ranking_sorts_an_all_feasible_population_by_cost(f, probability, seed):
    rule = StochasticRanking(probability=probability).rule(Constrained(), np.random.default_rng(seed))
    assert np.array_equal(f[rule.order(f, np.zeros_like(f))], np.sort(f))


def test_stochastic_ranking_draws_from_the_runs_generator():
    f = np.arange(20.0)
    v = np.arange(20.0)[::-1].copy()
    orders = [StochasticRanking().rule(Constrained(), np.random.default_rng(s)).order(f, v) for s in (1, 1, 2)]
    assert np.array_equal(orders[0], orders[1]) and not np.array_equal(orders[0], orders[2])


def numpy_stochastic_ranking(costs, violation, rng, probability, sweeps):
    """Stochastic ranking written with numpy, half-sweep by half-sweep (the form the compiled
    sweep replaced): the reference order and draws."""
    n = costs.shape[0]
    index = np.arange(n)
    for _ in range(sweeps or n):
        swapped = False
        for parity in (0, 1):
            left = np.arange(parity, n - 1, 2)
            if left.size == 0:
                continue
            a, b = index[left], index[left + 1]
            by_cost = ((violation[a] <= 0) & (violation[b] <= 0)) | (rng.random(left.shape) < probability)
            swap = np.where(by_cost, costs[a] > costs[b], violation[a] > violation[b])
            if swap.any():
                swapped = True
                index[left[swap]], index[left[swap] + 1] = b[swap], a[swap]
        if not swapped:
            break
    return index


ranking_rows = st.integers(0, 40).flatmap(lambda n: st.tuples(
    arrays(float, n, elements=st.one_of(st.floats(-1e3, 1e3), st.sampled_from([np.nan, np.inf, -np.inf, 0.0]))),
    arrays(float, n, elements=st.one_of(st.just(0.0), st.floats(1e-6, 1e3), st.just(np.nan)))))


@settings(max_examples=300)
@given(ranking_rows, st.floats(0, 1), st.one_of(st.none(), st.integers(1, 50)), st.integers(0, 2**31))
def test_stochastic_ranking_gives_the_order_and_draws_of_its_numpy_form(rows, probability, sweeps, seed):
    f, v = rows
    rule = StochasticRanking(probability=probability, sweeps=sweeps).rule(Constrained(), np.random.default_rng(seed))
    reference_rng = np.random.default_rng(seed)
    assert np.array_equal(rule.order(f, v), numpy_stochastic_ranking(f, v, reference_rng, probability, sweeps))
    assert rule.rng.bit_generator.state == reference_rng.bit_generator.state   # the same number of draws


@pytest.mark.parametrize("method", [Penalty(), Feasibility(), Epsilon(), StochasticRanking()])
def test_an_unconstrained_problem_gets_the_cost_rule_under_every_method(method):
    class Plain:
        n_ieq = n_eq = 0

    rule = method.rule(Plain(), np.random.default_rng(0))
    assert type(rule).__name__ == "ComparisonRule"


def test_the_registry_builds_the_four_methods_by_name():
    registry = get_registry()
    assert set(registry.constraint_methods) >= {"penalty", "feasibility", "epsilon", "stochastic_ranking"}
    assert registry.constraint_methods["epsilon"].provider == "standard"
    assert registry.make_constraint_method("epsilon", cp=3.0) == Epsilon(cp=3.0)
    with pytest.raises(UnknownNameError, match="did you mean 'epsilon'"):
        registry.make_constraint_method("epsilom")
    with pytest.raises(ConfigError, match="cp"):
        registry.make_constraint_method("epsilon", cp=-1)
    with pytest.raises(ConfigError, match="constraint_params go with"):
        registry.constraint_method(Epsilon(), {"cp": 2})
