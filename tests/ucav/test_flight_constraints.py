"""A plan's problem in the constrained form (C1, C4): six inequality constraints, the paper's
penalty bit for bit by default, and another constraint-handling method per flight."""

import numpy as np
import pytest

from metaswarm import ConfigError
from metaswarm.constraints import Feasibility, Penalty, violation
from metaswarm.tools.config import algorithm_spec
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.flight import FlightParams, fly
from metaswarm_ucav.flight.replan import (FLOWN_CONSTRAINT_KEYS, FlownUcavProblem, ReplanProblem, belief_scenario,
                                          flown_penalty, separation_penalty, vehicle_penalty)
from metaswarm_ucav.flight.team import SeparationCheck


def _problems():
    sc = bundled_scenario("case1")
    limits = FlightParams(max_climb=20.0, max_dive=20.0, min_height=0.5)
    other_t = np.linspace(0.0, 60.0, 40)
    other = np.stack([np.linspace(sc.start_point[i], sc.target_point[i], 40) for i in range(3)], axis=1)
    separation = SeparationCheck([(other_t, other)], 3.0, sc.ucav.speed, 0.0, 0.5)
    take_off = FlownUcavProblem(belief_scenario(sc, sc.start_point, list(sc.zones), sc.max_length, sc.waypoints), 0.5)
    take_off.separation, take_off.limits = separation, limits
    replan = ReplanProblem(belief_scenario(sc, (20.0, 30.0, 2.0), list(sc.zones), sc.max_length, 6), (0.6, 0.8, 0.0),
                           8.0, 0.5)
    replan.separation, replan.limits = separation, limits
    return sc, take_off, replan


def _old_penalised_cost(problem, X):
    """The plan's cost as it was written before the constrained form: Eq. (2) plus the flown terms."""
    W = problem.polylines(X)
    F = problem.cost.total(W, problem.sample_step)
    F = F + flown_penalty(problem.scenario, W, problem.sample_step, problem.limits.min_height)
    return F + separation_penalty(problem.scenario, problem.separation, W) + vehicle_penalty(problem.scenario, W, problem.limits)


@pytest.mark.parametrize("which", ["take_off", "replan"])
def test_the_default_method_ranks_by_the_penalised_cost_bit_for_bit(which):
    sc, take_off, replan = _problems()
    problem = take_off if which == "take_off" else replan
    rng = np.random.default_rng(3)
    X = problem.lower + rng.random((400, problem.dimension)) * (problem.upper - problem.lower)
    ev = problem.evaluate(X)
    assert problem.n_ieq == 6 and ev.ineq.shape == (400, 6)
    rule = Penalty().rule(problem, np.random.default_rng(0))
    fitness = rule.fitness_of(ev, ev.costs, violation(ev))
    old = _old_penalised_cost(problem, X)
    assert np.array_equal(fitness, old)
    assert np.array_equal(problem.total(X), old)
    extra = ev.ineq[:, 3:]
    assert (extra >= 0).all()
    # the sample is rich enough to mean something: every flown constraint is violated by some rows, and
    # some rows violate two or more constraints (where the penalty's two forms differ)
    assert (extra > 0).any(axis=0).tolist() == [True] * len(FLOWN_CONSTRAINT_KEYS)
    assert ((ev.ineq > 0).sum(axis=1) >= 2).any()


def test_feasibility_prefers_a_row_that_meets_the_flown_constraints():
    sc, take_off, _ = _problems()
    rng = np.random.default_rng(5)
    X = take_off.lower + rng.random((200, take_off.dimension)) * (take_off.upper - take_off.lower)
    ev = take_off.evaluate(X)
    v = violation(ev)
    rule = Feasibility().rule(take_off, np.random.default_rng(0))
    best = rule.best(rule.fitness_of(ev, ev.costs, v), v)
    assert v[best] == v.min()


def test_a_flight_plans_with_the_method_it_names_and_refuses_an_unknown_one():
    sc = bundled_scenario("case1")
    alg = algorithm_spec({"name": "de", "population_size": 10})
    small = dict(budget=150, initial_budget=300, check_every=2.0, measure_step=0.2, sample_step=1.0, replan_every=10.0)
    default = fly(sc, None, alg, FlightParams(**small), seed=2)
    penalty = fly(sc, None, alg, FlightParams(**small, constraint_handling="penalty"), seed=2)
    feasible = fly(sc, None, alg, FlightParams(**small, constraint_handling="feasibility"), seed=2)
    assert [p.predicted_cost for p in penalty.plans] == [p.predicted_cost for p in default.plans]
    assert [p.x.tolist() for p in feasible.plans] != [p.x.tolist() for p in default.plans]
    assert all(np.isfinite(p.predicted_cost) for p in feasible.plans)
    with pytest.raises(ConfigError, match="unknown constraint method 'no_such'"):
        from metaswarm.base.params import validate_params

        validate_params(FlightParams, {**small, "constraint_handling": "no_such"}, "flight")
