"""The conformance suite itself catches broken plugins (so passing it means something)."""

import numpy as np
import pytest
from pydantic import BaseModel, ConfigDict, Field

from metaswarm import EVALUATE, Operator, Optimizer, Pipeline, Problem, UniformInit
from metaswarm.boundary import Clip
from metaswarm.testing import check_algorithm, check_operator, check_problem


class Params(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    step: float = Field(0.1, gt=0)


class GoodOp(Operator):
    name = "good"
    Params = Params

    def step(self, state, ctx):
        return {"X": state.X + self.params.step * ctx.rng.standard_normal(state.X.shape)}


class MutatingOp(GoodOp):
    name = "mutating"

    def step(self, state, ctx):
        state.X += 0.1
        return {"X": state.X}


class GlobalRandomOp(GoodOp):
    name = "global_random"

    def step(self, state, ctx):
        return {"X": state.X + np.random.standard_normal(state.X.shape)}


class LaxParams(BaseModel):
    step: float = 0.1  # no range declared, extra keys ignored


class LaxOp(GoodOp):
    name = "lax"
    Params = LaxParams


class DtypeOp(GoodOp):
    name = "dtype"

    def step(self, state, ctx):
        return {"X": state.X.astype(np.float32)}


class UndeclaredOp(GoodOp):
    name = "undeclared"

    def step(self, state, ctx):
        return {"X": state.X, "secret": 1}


class LeakyBoundary(Clip):
    name = "leaky"

    def step(self, state, ctx):
        return {"X": np.clip(state.X, ctx.lower - 1, ctx.upper)}


def test_good_operator_passes():
    check_operator(GoodOp)


@pytest.mark.parametrize(
    "cls, message",
    [
        (MutatingOp, "modified its input state"),
        (GlobalRandomOp, "same seed gave different output"),
        (LaxOp, "unknown hyperparameter"),
        (DtypeOp, "changed dtype"),
        (UndeclaredOp, "not listed in 'provides'"),
        (LeakyBoundary, "outside the box"),
    ],
)
def test_broken_operators_fail(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_operator(cls)


def walker(n=10):
    return Optimizer(Pipeline(GoodOp(), Clip(), EVALUATE), population_size=n)


class Shifting(Operator):
    """Pulls everything to the box centre: 'converges' to the wrong place on a shifted sphere."""

    name = "to_centre"

    def step(self, state, ctx):
        return {"X": 0.5 * (state.X + 0.5 * (ctx.lower + ctx.upper))}


def test_good_algorithm_passes():
    check_algorithm(walker)


def test_centre_biased_algorithm_fails():
    with pytest.raises(AssertionError, match="centre of the box|no progress"):
        check_algorithm(lambda: Optimizer(Pipeline(Shifting(), EVALUATE), population_size=10))


def test_nondeterministic_algorithm_fails():
    with pytest.raises(AssertionError, match="same seed"):
        check_algorithm(lambda: Optimizer(Pipeline(GlobalRandomOp(), Clip(), EVALUATE), population_size=10))


class RowwiseBroken(Problem):
    def __init__(self):
        super().__init__([-1] * 3, [1] * 3)

    def evaluate(self, X):
        return np.sum(X, axis=1) - X.mean()  # depends on the batch


class WrongOptimum(Problem):
    def __init__(self):
        super().__init__([-1] * 2, [1] * 2, optimum_cost=0.0, optimum_x=[0.5, 0.5])

    def evaluate(self, X):
        return np.sum(X * X, axis=1)


class Mutates(Problem):
    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        X *= 2
        return X[:, 0]


@pytest.mark.parametrize("problem, message", [(RowwiseBroken(), "row-by-row"), (WrongOptimum(), "known optimum"), (Mutates(), "modified its input")])
def test_broken_problems_fail(problem, message):
    with pytest.raises(AssertionError, match=message):
        check_problem(problem)


def test_uniform_init_builds_requested_population():
    from metaswarm.testing import example_state

    op = UniformInit(population_size=7)
    state, ctx = example_state(op, n=3, d=2)
    out = op.step(state, ctx)
    assert out["X"].shape == (7, 2) and out["V"].shape == (7, 2)
    assert np.all(np.abs(out["V"]) <= 0.1 * ctx.span)
