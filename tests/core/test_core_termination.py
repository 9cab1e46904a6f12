"""Termination criteria on their own: when each is met, how they combine, what bad values say."""

import math
import time

import pytest

from metaswarm import AnyOf, ConfigError, MaxEvaluations, MaxIterations, Stagnation, TargetCost, WallTime, termination
from metaswarm.core.termination import Progress, limits


def progress(iteration=0, evaluations=0, best_cost=1.0, started=None, last_improvement=0):
    return Progress(iteration, evaluations, best_cost, time.perf_counter() if started is None else started, last_improvement)


def test_each_criterion_is_met_from_its_threshold_on():
    assert not MaxIterations(5).met(progress(iteration=4)) and MaxIterations(5).met(progress(iteration=5))
    assert not MaxEvaluations(50).met(progress(evaluations=49)) and MaxEvaluations(50).met(progress(evaluations=50))
    assert not TargetCost(0.5).met(progress(best_cost=0.5000001)) and TargetCost(0.5).met(progress(best_cost=0.5))
    assert not Stagnation(3).met(progress(iteration=9, last_improvement=7))
    assert Stagnation(3).met(progress(iteration=10, last_improvement=7))
    assert not WallTime(60).met(progress()) and WallTime(0.01).met(progress(started=time.perf_counter() - 0.02))


def test_any_of_is_met_when_one_criterion_is_and_flattens():
    t = MaxIterations(5) | (TargetCost(0.0) | MaxEvaluations(100))
    assert isinstance(t, AnyOf) and [c.reason for c in t.criteria] == ["max_iterations", "target_cost", "max_evaluations"]
    assert not t.met(progress(iteration=4, evaluations=99, best_cost=1.0))
    assert t.met(progress(iteration=4, evaluations=100, best_cost=1.0))
    assert t.met(progress(iteration=4, evaluations=0, best_cost=-1.0))
    assert repr(t) == "MaxIterations(n=5) | TargetCost(target=0.0) | MaxEvaluations(n=100)"
    assert AnyOf(t).criteria == t.criteria


def test_limits_are_the_tightest_budgets():
    assert limits(MaxIterations(7) | MaxIterations(5) | MaxEvaluations(90) | TargetCost(1.0)) == (5, 90)
    assert limits(TargetCost(1.0)) == (None, None)
    assert limits(MaxEvaluations(3)) == (None, 3)


def test_builder_makes_each_criterion():
    assert termination(iterations=5) == MaxIterations(5)
    t = termination(iterations=5, evaluations=100, target=0.5, stagnation=9, seconds=2.0)
    assert t.criteria == (MaxIterations(5), MaxEvaluations(100), TargetCost(0.5), Stagnation(9), WallTime(2.0))


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: MaxIterations(0), "iterations = 0 is invalid: must be a whole number >= 1"),
        (lambda: MaxIterations(2.5), "iterations = 2.5 is invalid: must be a whole number >= 1"),
        (lambda: MaxIterations(True), "iterations = True is invalid"),
        (lambda: MaxEvaluations(-1), "evaluations = -1 is invalid: must be a whole number >= 1"),
        (lambda: Stagnation(0), "stagnation = 0 is invalid: must be a whole number >= 1"),
        (lambda: TargetCost(math.nan), "target = nan is invalid: must be a finite number"),
        (lambda: TargetCost(-math.inf), "target = -inf is invalid: must be a finite number"),
        (lambda: WallTime(0), "seconds = 0 is invalid: must be a positive number"),
        (lambda: WallTime(math.inf), "seconds = inf is invalid: must be a positive number"),
        (lambda: AnyOf(), "a termination needs at least one criterion"),
        (lambda: termination(), "no termination given: set iterations, evaluations, target, stagnation or seconds"),
    ],
)
def test_bad_values_are_named(make, message):
    with pytest.raises(ConfigError, match=f"^{message.replace('(', '[(]').replace(')', '[)]')}"):
        make()
