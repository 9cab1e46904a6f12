"""C9 across the built-in operators: check_ranks_through_rule over every registered operator and
algorithm, CMA-ES included, and a raw-cost operator caught. Unconstrained runs are unchanged by the rule (the pinned results elsewhere)."""

from __future__ import annotations

import numpy as np
import pytest

from metaswarm import Operator, get_registry
from metaswarm.testing.comparison_checks import N_ROWS, check_ranks_through_rule

REGISTRY = get_registry()


def _cases(table):
    return sorted(table)


#: the probe population has N_ROWS rows; CMA-ES samples λ of them
PROBE_PARAMS = {"cmaes": {"population_size": N_ROWS}}


@pytest.mark.parametrize("name", _cases(REGISTRY.algorithms))
def test_every_algorithm_ranks_through_the_rule(name):
    check_ranks_through_rule(REGISTRY.make_algorithm(name, **PROBE_PARAMS.get(name, {})))


#: jade_selection reads jade_trial's draws, and CMA-ES's operators the distribution cma_start makes:
#: they are checked inside their algorithms above
STANDALONE = sorted(n for n, r in REGISTRY.operators.items()
                    if r.provider != "cmaes" and n != "jade_selection")


@pytest.mark.parametrize("name", STANDALONE)
def test_every_operator_ranks_through_the_rule(name):
    cls = REGISTRY.operator_class(name)
    declared = check_ranks_through_rule(cls)
    assert declared == ([name] if cls.compares_rows else [])


def test_the_operators_that_compare_rows_are_the_expected_ones():
    comparing = {n for n, r in REGISTRY.operators.items() if r.obj.compares_rows}
    assert {"personal_best", "de_selection", "jade_trial", "jade_selection", "landmark_halving",
            "parallel_landmark", "predator_prey", "prey_selection", "cma_mean"} <= comparing


class RawPersonalBest(Operator):
    """A personal best that compares raw costs: what C9 forbids."""

    name = "raw_personal_best"
    provides = ("pbest_X", "pbest_cost")
    compares_rows = True
    deterministic = True

    def step(self, state, ctx):
        better = state.costs < state.pbest_cost
        return {"pbest_X": np.where(better[:, None], state.X, state.pbest_X),
                "pbest_cost": np.where(better, state.costs, state.pbest_cost)}


class RawHalving(Operator):
    """Keeps the cheaper half by raw cost and does not even declare that it compares rows."""

    name = "raw_halving"
    provides = ("X", "costs")
    resizes_population = True

    def step(self, state, ctx):
        keep = np.argsort(state.costs)[: state.X.shape[0] // 2]
        return {"X": state.X[keep], "costs": state.costs[keep]}


class DeclaredButIdle(Operator):
    name = "declared_but_idle"
    compares_rows = True
    deterministic = True

    def step(self, state, ctx):
        return {"X": state.X}


def test_a_raw_cost_personal_best_fails():
    with pytest.raises(AssertionError, match="'raw_personal_best' does not compare rows through ctx.rule"):
        check_ranks_through_rule(RawPersonalBest)


def test_an_undeclared_raw_sort_fails_and_is_named_undeclared():
    with pytest.raises(AssertionError, match="does not declare compares_rows"):
        check_ranks_through_rule(RawHalving())


def test_a_declaration_without_a_comparison_fails():
    with pytest.raises(AssertionError, match="no comparison was reached"):
        check_ranks_through_rule(DeclaredButIdle)


def test_the_check_takes_only_operators_and_algorithms():
    with pytest.raises(TypeError, match="takes an Operator"):
        check_ranks_through_rule("pso")
