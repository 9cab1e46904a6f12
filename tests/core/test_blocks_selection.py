"""The one greedy selection (metaswarm.blocks.selection): its tie rule, DE's and the prey's
readings of it (A16, A13), rows never getting worse, violations carried (C9)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from metaswarm import RunContext, SwarmState
from metaswarm.blocks.selection import GreedySelection
from metaswarm.constraints.methods import FeasibilityRule
from metaswarm_de.operators import DeSelection
from metaswarm_predator_prey import PreySelection


def state(costs, parent_cost, **extra):
    n = len(costs)
    X = np.arange(n, dtype=float)[:, None] + 0.5
    return SwarmState(X=X, costs=np.asarray(costs, float), parent_X=-X, parent_cost=np.asarray(parent_cost, float),
                      best_x=None, best_cost=math.inf, iteration=1, evaluations=n, **extra)


def ctx(rule=None):
    c = RunContext.for_bounds([-10.0], [10.0], seed=0)
    if rule is not None:
        c.rule = rule
    return c


def test_the_tie_rule_decides_equal_rows():
    st_ = state([1.0, 5.0, math.inf], [2.0, 5.0, 1.0])
    keep = GreedySelection(ties="keep_parent").step(st_, ctx())
    take = GreedySelection(ties="take_new").step(st_, ctx())
    assert keep["X"][:, 0].tolist() == [0.5, -1.5, -2.5] and keep["costs"].tolist() == [1.0, 5.0, 1.0]
    assert take["X"][:, 0].tolist() == [0.5, 1.5, -2.5] and take["costs"].tolist() == [1.0, 5.0, 1.0]


def test_de_takes_ties_and_the_prey_keeps_its_place():
    assert DeSelection().params.ties == "take_new" and PreySelection().params.ties == "keep_parent"
    assert isinstance(DeSelection(), GreedySelection) and isinstance(PreySelection(), GreedySelection)


@given(st.lists(st.tuples(st.floats(-1e6, 1e6) | st.just(math.inf), st.floats(-1e6, 1e6)), min_size=1, max_size=20),
       st.sampled_from(["keep_parent", "take_new"]))
def test_no_row_gets_worse(pairs, ties):
    new, old = zip(*pairs)
    out = GreedySelection(ties=ties).step(state(new, old), ctx())
    assert np.all(out["costs"] <= np.asarray(old)) and np.all(out["costs"] == np.minimum(new, old))


def test_a_feasible_parent_beats_a_cheaper_infeasible_trial_and_violations_follow_their_rows():
    st_ = state([0.1, 3.0], [2.0, 4.0], violation=np.array([1.0, 0.0]), parent_violation=np.array([0.0, 0.0]))
    out = GreedySelection(ties="take_new").step(st_, ctx(FeasibilityRule()))
    assert out["costs"].tolist() == [2.0, 3.0] and out["violation"].tolist() == [0.0, 0.0]
    assert out["X"][:, 0].tolist() == [-0.5, 1.5]


@pytest.mark.parametrize("name", ["greedy_selection", "de_selection", "prey_selection"])
def test_registered(registry, name):
    assert issubclass(registry.operator_class(name), GreedySelection)
