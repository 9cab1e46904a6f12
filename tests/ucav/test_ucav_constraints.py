"""The UCAV problems as constrained problems (spec C4): three inequality constraints, the paper's
penalty cost as the ``penalty`` method's ``"constraint"`` form, and the other methods on them."""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import metaswarm as ms
from metaswarm.base.errors import ConfigError
from metaswarm.cli.main import main
from metaswarm.constraints import Evaluation, Penalty, violation
from metaswarm.constraints.methods import PenaltyRule, constraint_penalised
from metaswarm.registry import get_registry
from metaswarm_ucav.cost import CONSTRAINT_KEYS

REGISTRY = get_registry()
FIXTURE = Path(__file__).parent / "data" / "reproduce_best_paths.json"
NAMES = ("ucav-case1", "ucav-case2", "ucav-case3", "ucav-spso-terrain")


@pytest.fixture(scope="module", params=NAMES)
def problem(request):
    return REGISTRY.make_problem(request.param)


def rows(problem, n=400, seed=0):
    """Random rows, and rows near the stored best paths of that problem (feasible and not)."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(problem.lower, problem.upper, (n, problem.dimension))
    best = [item["x"] for item in json.loads(FIXTURE.read_text())["paths"]
            if item["problem"] == problem.name and len(item["x"]) == problem.dimension]
    if best:
        B = np.asarray(best)
        near = B[rng.integers(0, len(B), n)] + rng.normal(size=(n, problem.dimension)) * 1e-3 * (problem.upper - problem.lower)
        X = np.concatenate([X, B, np.clip(near, problem.lower, problem.upper)])
    return X


def test_evaluate_is_the_objective_and_three_constraints(problem):
    X = rows(problem)
    ev = problem.evaluate(X)
    t = problem.terms(X)
    assert problem.n_ieq == 3 and problem.n_eq == 0 and len(CONSTRAINT_KEYS) == 3
    assert isinstance(ev, Evaluation) and ev.ineq.shape == (X.shape[0], 3) and ev.eq is None
    assert np.array_equal(ev.costs, t.length + t.altitude + t.danger)
    assert np.array_equal(ev.ineq[:, 0], t.L_nf / t.L_traj)
    assert np.array_equal(ev.ineq[:, 1], t.L_under / t.L_traj)
    assert np.array_equal(ev.ineq[:, 2], t.N_impossible / t.N_total)
    assert (ev.ineq >= 0).all()


def test_feasible_iff_violation_zero_iff_certified_verdict(problem):
    X = rows(problem, seed=1)
    ev = problem.evaluate(X)
    feasible = violation(ev) == 0
    t = problem.terms(X)
    assert np.array_equal(feasible, t.feasible)
    assert np.array_equal(feasible, (ev.ineq <= 0).all(axis=1))
    if problem.name != "ucav-spso-terrain":  # the stored best paths hold feasible and infeasible ones
        assert feasible.any() and not feasible.all()


def test_the_default_rule_gives_the_papers_cost_bit_for_bit(problem):
    X = rows(problem, seed=2)
    ev = problem.evaluate(X)
    rule = problem.constraint_handling.rule(problem, np.random.default_rng(0))
    assert isinstance(rule, PenaltyRule) and rule.form == "constraint" and rule.factor == problem.scenario.penalty
    F = problem.terms(X).total
    assert np.array_equal(rule.fitness_of(ev, ev.costs, violation(ev)), F)
    assert np.array_equal(problem.penalised_cost(ev), F)
    assert np.array_equal(problem.total(X), F)


def test_the_row_form_adds_one_penalty_per_row():
    """C5's ``f + P·[v > 0] + v`` differs from the paper's cost exactly on rows with two or more
    violated constraints."""
    p = REGISTRY.make_problem("ucav-case1")
    X = rows(p, seed=3)
    ev = p.evaluate(X)
    v = violation(ev)
    row_rule = Penalty(form="row").rule(p, np.random.default_rng(0))
    assert row_rule.factor == 5.0
    F_row = row_rule.fitness_of(ev, ev.costs, v)
    assert np.array_equal(F_row, ev.costs + 5.0 * (v > 0) + v)
    several = (ev.ineq > 0).sum(axis=1) >= 2
    assert several.any()
    F = p.penalised_cost(ev)
    assert np.allclose(F[~several], F_row[~several], rtol=1e-14, atol=0)
    assert np.all(F[several] > F_row[several] + 4.9)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 3), st.floats(0, 2), st.floats(0, 2), st.floats(0, 2)), min_size=1, max_size=20),
       st.floats(0, 10))
def test_constraint_form_adds_p_plus_the_term_for_each_violated_constraint(data, factor):
    a = np.asarray(data)
    f, G = a[:, 0], a[:, 1:] * (a[:, 1:] > 1)  # about half the values 0 (met)
    expected = f.copy()
    for j in range(3):
        expected = expected + np.where(G[:, j] > 0, factor + G[:, j], 0.0)
    assert np.array_equal(constraint_penalised(f, Evaluation(f, G), factor), expected)


def test_an_unjudged_row_ranks_last_and_a_bad_form_is_named():
    f = np.array([0.5, 0.5])
    G = np.array([[0.0], [np.nan]])
    assert constraint_penalised(f, Evaluation(f, G), 5.0).tolist() == [0.5, np.inf]
    with pytest.raises(ConfigError, match="form"):
        Penalty(form="rows")

    class Odd:
        n_ieq, penalty_form, name = 1, "per-row", "odd"

    with pytest.raises(ConfigError, match="penalty_form = 'per-row'"):
        Penalty().rule(Odd(), np.random.default_rng(0))


def test_a_default_run_ranks_by_the_papers_cost():
    p = REGISTRY.make_problem("ucav-case1", waypoints=4)
    default = REGISTRY.make_algorithm("pso", population_size=20).run(p, ms.MaxIterations(6), seed=5)
    explicit = REGISTRY.make_algorithm("pso", population_size=20).run(
        p, ms.MaxIterations(6), seed=5, constraint_handling=Penalty(form="constraint", factor=5.0))
    assert default == explicit
    assert default.best_cost == p.total(default.best_x[None])[0]
    assert min(default.history_best) == default.best_cost


def test_feasibility_runs_on_case1_from_the_command_line(capsys):
    assert main(["run", "--problem", "ucav-case1", "--algorithm", "pso",
                 "--iterations", "5", "--seed", "1", "--constraint-handling", "feasibility", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    c = out["constraints"]
    assert c["method"] == "feasibility"
    p = REGISTRY.make_problem("ucav-case1")
    x = np.asarray(out["best_x"])
    ev = p.evaluate(x[None])
    assert out["best_cost"] == c["objective"] == ev.costs[0]   # feasibility ranks by f, no penalty in it
    assert c["violation"] == violation(ev)[0]
    assert (c["violation"] == 0) is bool(p.terms(x).feasible[0])
    assert c["first_feasible_evaluation"] is not None   # once a feasible row is seen, the best is feasible
    assert c["violation"] == 0 and c["best_feasible_cost"] == out["best_cost"]
