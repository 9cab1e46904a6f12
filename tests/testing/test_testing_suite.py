"""The conformance suite itself catches broken plugins (so passing it means something)."""

import math

import numpy as np
import pytest
from pydantic import BaseModel, ConfigDict, Field

from metaswarm import EVALUATE, Operator, Optimizer, Params, Pipeline, Problem, UniformInit
from metaswarm.blocks.boundary import Clip
from metaswarm.testing import check_algorithm, check_operator, check_problem


class StepParams(Params):
    step: float = Field(0.1, gt=0)


class GoodOp(Operator):
    name = "good"
    Params = StepParams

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


class LaxParams(Params):
    model_config = ConfigDict(extra="ignore")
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


class FirstDimensionBoundary(Clip):
    """Clips every dimension to the bounds of the first one."""

    name = "first_dimension_clip"

    def step(self, state, ctx):
        return {"X": np.clip(state.X, ctx.lower[0], ctx.upper[0])}


class SymmetricBoundary(Clip):
    """Assumes lower = -upper."""

    name = "symmetric_clip"

    def step(self, state, ctx):
        return {"X": np.clip(state.X, -ctx.upper, ctx.upper)}


class IterationSeededOp(GoodOp):
    """Draws its noise from a generator seeded by the iteration: the run seed is ignored."""

    name = "iteration_seeded"

    def step(self, state, ctx):
        rng = np.random.default_rng(state.iteration)
        return {"X": state.X + self.params.step * rng.standard_normal(state.X.shape)}


class SpanShrinkingOp(GoodOp):
    """Shrinks the search span in place (every later operator sees a smaller box)."""

    name = "span_shrinking"

    def step(self, state, ctx):
        ctx.span *= 0.5
        return {"X": state.X + ctx.span * ctx.rng.standard_normal(state.X.shape)}


class LowerMovingOp(GoodOp):
    name = "lower_moving"

    def step(self, state, ctx):
        ctx.lower = ctx.lower - 1.0
        return super().step(state, ctx)


class SelfAdaptingOp(GoodOp):
    """Keeps its step size on the operator object: a second run starts where the first ended."""

    name = "self_adapting"

    def step(self, state, ctx):
        self.sigma = getattr(self, "sigma", 1.0) * 0.7
        return {"X": state.X + self.sigma * ctx.rng.standard_normal(state.X.shape) * ctx.span}


class FalselyDeterministic(GoodOp):
    name = "falsely_deterministic"
    deterministic = True


class UndeclaredDeterministic(GoodOp):
    name = "undeclared_deterministic"

    def step(self, state, ctx):
        return {"X": 0.5 * (state.X + state.global_best())}


def test_good_operator_passes():
    check_operator(GoodOp)


class Halfway(UndeclaredDeterministic):
    name = "halfway"
    deterministic = True


def test_a_declared_deterministic_operator_passes():
    check_operator(Halfway)


@pytest.mark.parametrize(
    "cls, message",
    [
        (MutatingOp, "modified its input state"),
        (GlobalRandomOp, "same seed gave different output"),
        (LaxOp, "unknown hyperparameter"),
        (DtypeOp, "changed dtype"),
        (UndeclaredOp, "not listed in 'provides'"),
        (LeakyBoundary, "left positions outside the box"),
        (FirstDimensionBoundary, r"left positions outside the box \(row \d+, dimension [1-9]"),
        (SymmetricBoundary, "left positions outside the box"),
        (IterationSeededOp, "its output does not depend on the seed of ctx.rng"),
        (SpanShrinkingOp, r"modified the run context \(ctx.span"),
        (LowerMovingOp, r"modified the run context \(ctx.lower"),
        (SelfAdaptingOp, "same seed gave different output"),
        (FalselyDeterministic, "declares deterministic = True but its output changes with the seed"),
        (UndeclaredDeterministic, "declare deterministic = True if it draws none"),
    ],
)
def test_broken_operators_fail(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_operator(cls)


def test_example_state_box_differs_per_dimension_and_sign():
    from metaswarm.testing import example_state

    state, ctx = example_state(GoodOp(), n=5, d=4)
    assert len(set(ctx.lower.tolist())) == 4 and len(set(ctx.span.tolist())) == 4
    assert np.any(ctx.lower < 0) and np.any(ctx.lower > 0) and np.any(ctx.upper < 0)
    assert not np.allclose(ctx.lower, -ctx.upper)
    assert np.all((state.X >= ctx.lower) & (state.X <= ctx.upper))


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


def test_algorithm_keeping_state_on_its_operator_fails_when_run_twice():
    with pytest.raises(AssertionError, match="the same optimizer object run twice with one seed gave different results"):
        check_algorithm(lambda: Optimizer(Pipeline(SelfAdaptingOp(), Clip(), EVALUATE), population_size=10))


def test_algorithm_without_a_boundary_step_fails():
    with pytest.raises(AssertionError, match=r"asked for a point outside the box \(row \d+, dimension \d+: .* not in \["):
        check_algorithm(lambda: Optimizer(Pipeline(GoodOp(step=1.0), EVALUATE), population_size=10))


def test_algorithm_clipping_with_the_first_dimension_bounds_fails():
    with pytest.raises(AssertionError, match="asked for a point outside the box"):
        check_algorithm(lambda: Optimizer(Pipeline(GoodOp(), FirstDimensionBoundary(), EVALUATE), population_size=10))


def test_algorithm_that_declares_it_may_leave_the_box_passes_that_check():
    check_algorithm(
        lambda: Optimizer(Pipeline(GoodOp(step=0.3), EVALUATE), population_size=10, may_leave_box=True),
        convergence_evaluations=4000,
    )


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


class SortsBigBatches(Problem):
    """Correct row by row and for small batches; batches of more than 32 rows come back sorted."""

    name = "sorts_big_batches"

    def __init__(self):
        super().__init__([-1] * 3, [1] * 3)

    def evaluate(self, X):
        f = np.sum(X * X, axis=1)
        return np.sort(f) if len(f) > 32 else f


class ChunkedWrongly(Problem):
    """Evaluates in chunks of 64 rows and forgets the last, partial chunk."""

    name = "chunked_wrongly"

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        f = np.zeros(len(X))
        full = len(X) // 64 * 64 if len(X) > 64 else len(X)
        f[:full] = np.sum(X[:full] ** 2, axis=1)
        return f


class LocalOptimum(Problem):
    """A double well whose stated optimum (x = 0.6, cost 0) is the shallower of its two minima
    (the deeper one: x = −0.6, cost −0.01 per dimension)."""

    name = "local_optimum"

    def __init__(self, d=2):
        super().__init__([-1] * d, [1] * d, optimum_cost=0.0, optimum_x=[0.6] * d)

    def evaluate(self, X):
        return np.sum(np.minimum((X - 0.6) ** 2, (X + 0.6) ** 2 - 0.01), axis=1)


class SlightlyOffOptimum(Problem):
    """States x = 0.52 (cost 0.0004 per dimension) as the optimum of a bowl centred at 0.5: uniform
    samples rarely come that close, the pattern search from the best of them does."""

    name = "slightly_off_optimum"

    def __init__(self, d=2):
        super().__init__([-1] * d, [1] * d, optimum_cost=0.0004 * d, optimum_x=[0.52] * d)

    def evaluate(self, X):
        return np.sum((X - 0.5) ** 2, axis=1)


class SingleRowsDiffer(Problem):
    """Right for batches, wrong for a batch of one row (a special case that forgot a term)."""

    name = "single_rows_differ"

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        return np.full(len(X), 7.0) if len(X) == 1 else np.zeros(len(X))


class ColumnCosts(Problem):
    """Costs as a column, shape (n, 1)."""

    name = "column_costs"

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        return np.sum(X * X, axis=1, keepdims=True)


class IntegerCosts(Problem):
    name = "integer_costs"

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        return np.round(10 * X[:, 0]).astype(np.int64)


class ShortBigBatches(Problem):
    """Right for small batches; a batch of more than 100 rows loses its last row."""

    name = "short_big_batches"

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        f = np.sum(X * X, axis=1)
        return f[:-1] if len(f) > 100 else f


class OptimumOffBy(Problem):
    """A bowl whose cost at its stated optimum (0.5, 0.5) is ``off`` above the stated cost 0."""

    def __init__(self, off):
        super().__init__([-1] * 2, [1] * 2, optimum_cost=0.0, optimum_x=[0.5, 0.5])
        self.name, self.off = f"off_by_{off:g}", off

    def evaluate(self, X):
        return np.sum((X - 0.5) ** 2, axis=1) + self.off


class BatchIndexCosts(Problem):
    """A batch's costs are the row numbers; one row alone costs 7 plus its first coordinate."""

    name = "batch_index_costs"

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        return np.array([7.0 + X[0, 0]]) if len(X) == 1 else np.arange(len(X), dtype=float)


def test_the_optimum_tolerance_is_one_millionth_of_the_cost_scale():
    check_problem(OptimumOffBy(1e-6))  # exactly at the tolerance: passes
    with pytest.raises(AssertionError, match=r"problem 'off_by_1.5e-06': cost at the known optimum is 1.5e-06, expected 0.0"):
        check_problem(OptimumOffBy(1.5e-6))


def test_a_batch_mismatch_names_the_first_row_and_both_of_its_costs():
    rng = np.random.default_rng(0)
    rng.random((16, 2))  # check_problem's first sample, then its batch of 301
    first = -1 + 2 * rng.random((301, 2))[0]
    with pytest.raises(AssertionError) as info:
        check_problem(BatchIndexCosts())
    assert str(info.value).endswith(f"(batch of 301, first at row 0: {np.float64(0.0)!r} != {np.float64(7.0 + first[0])!r})")


class WideBounds(Problem):
    name = "wide"

    def __init__(self):
        Problem.__init__(self, [0.0], [1.0])
        self.lower = np.array([-1.5e308])
        self.upper = np.array([1.5e308])

    def evaluate(self, X):
        return X[:, 0]


@pytest.mark.parametrize(
    "problem, message",
    [
        (RowwiseBroken(), "row-by-row"),
        (WrongOptimum(), "known optimum"),
        (Mutates(), "modified its input"),
        (SortsBigBatches(), r"batch evaluation differs from row-by-row \(batch of 301"),
        (ChunkedWrongly(), "batch evaluation differs from row-by-row"),
        (LocalOptimum(), r"the stated optimum 0.0 is not the minimum: sampling and a local search found -0.0"),
        (LocalOptimum(5), "the stated optimum 0.0 is not the minimum"),
        (SlightlyOffOptimum(), r"the stated optimum 0.0008 is not the minimum: sampling and a local search found \d"),
        (SlightlyOffOptimum(6), r"the stated optimum 0.0024\d* is not the minimum"),
        (WideBounds(), "width of the bounds overflows"),
        (ColumnCosts(), r"problem 'column_costs': evaluate returned shape \(16, 1\), expected \(16,\)$"),
        (IntegerCosts(), r"problem 'integer_costs': costs must be floats, got int64$"),
        (ShortBigBatches(), r"problem 'short_big_batches': evaluate of 301 rows returned shape \(300,\)$"),
        (SingleRowsDiffer(), r"batch evaluation differs from row-by-row \(batch of 301, first at row 0: "
                             r"(np\.float64\()?0\.0\)? != (np\.float64\()?7\.0\)?\)$"),
    ],
)
def test_broken_problems_fail(problem, message):
    with pytest.raises(AssertionError, match=message):
        check_problem(problem)


class OrderDependent(Problem):
    """Row by row right; in a batch, each cost is also nudged by its neighbour (a 'smoothing' bug)."""

    name = "order_dependent"

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        f = np.sum(X * X, axis=1)
        if len(f) > 1:
            f = f + 1e-3 * np.roll(f, 1)
        return f


def test_order_dependence_fails():
    with pytest.raises(AssertionError, match="batch evaluation differs from row-by-row"):
        check_problem(OrderDependent())


class RemembersOrder(Problem):
    """Right for every batch but a reordering of the first big one it saw (its costs reversed)."""

    name = "remembers_order"
    first = None

    def __init__(self):
        super().__init__([-1] * 2, [1] * 2)

    def evaluate(self, X):
        f = np.sum(X * X, axis=1)
        if len(X) == 301:
            if self.first is None:
                self.first = X.copy()
            elif not np.array_equal(X, self.first) and np.array_equal(np.sort(X, axis=0), np.sort(self.first, axis=0)):
                f = f[::-1].copy()
        return f


def test_permutation_check_names_the_property():
    """Row by row and prefixes agree, only the permuted batch does not."""
    with pytest.raises(AssertionError, match=r"evaluate\(X\[perm\]\) != evaluate\(X\)\[perm\]"):
        check_problem(RemembersOrder())


def test_a_good_problem_with_a_stated_optimum_passes():
    from metaswarm.testing.conformance import BoxSphere

    check_problem(BoxSphere(4))
    check_problem(LocalOptimumFixed())


class LocalOptimumFixed(LocalOptimum):
    """The same double well, stating its real optimum."""

    def __init__(self, d=2):
        Problem.__init__(self, [-1] * d, [1] * d, optimum_cost=-0.01 * d, optimum_x=[-0.6] * d)


def test_uniform_init_builds_requested_population():
    from metaswarm.testing import example_state

    op = UniformInit(population_size=7)
    state, ctx = example_state(op, n=3, d=2)
    out = op.step(state, ctx)
    assert out["X"].shape == (7, 2) and out["V"].shape == (7, 2)
    assert np.all(np.abs(out["V"]) <= 0.1 * ctx.span)


# ------------------------------------------------------------------------------ the suite's own helpers
def test_violating_values_lie_just_outside_each_declared_range():
    from metaswarm.testing.conformance import _violating_values

    class Ranges(BaseModel):
        count: int = Field(3, ge=1, le=10)
        rate: float = Field(0.5, ge=0.0, le=1.0)
        share: float = Field(0.5, gt=0.0, lt=1.0)
        free: float = 1.0

    fields = Ranges.model_fields
    assert _violating_values(fields["count"]) == [0, 11]
    assert _violating_values(fields["rate"]) == [-1e-3, 1.0 + 1e-3]
    assert _violating_values(fields["share"]) == [0.0, 1.0]
    assert _violating_values(fields["free"]) == []


def test_same_compares_arrays_exactly_and_nan_equal():
    from metaswarm.testing.conformance import _same

    a = np.array([1.0, np.nan])
    assert _same(a, a.copy()) and not _same(a, np.array([1.0, 2.0])) and not _same(a, a[:1])
    assert not _same(a, [1.0, np.nan]) and not _same([1.0], np.array([1.0]))
    assert _same(math.nan, math.nan) and _same(2, 2) and not _same(2, 3) and not _same(math.nan, 1.0)
    assert _same("x", "x") and not _same(None, 0.0)


def test_wild_positions_reach_past_both_bounds_of_every_dimension():
    from metaswarm.testing import example_state
    from metaswarm.testing.conformance import _wild

    state, ctx = example_state(GoodOp(), n=200, d=3)
    X = _wild(state, ctx).X
    assert np.all((X < ctx.lower).any(axis=0)) and np.all((X > ctx.upper).any(axis=0))
    moved = X - state.X
    assert np.all(np.abs(moved) <= 1.5 * ctx.span) and np.all((np.abs(moved) > 1.2 * ctx.span).any(axis=0))
    assert np.array_equal(state.X, example_state(GoodOp(), n=200, d=3)[0].X)  # the state itself is left alone


def test_box_sphere_bounds_and_optimum():
    from metaswarm.testing.conformance import EXAMPLE_BOUNDS, BoxSphere

    p = BoxSphere(6, shift=0.25)
    assert np.array_equal(p.lower, [EXAMPLE_BOUNDS[j % 4][0] for j in range(6)])
    assert np.array_equal(p.upper, [EXAMPLE_BOUNDS[j % 4][1] for j in range(6)])
    assert np.allclose(p.optimum_x, p.lower + 0.25 * (p.upper - p.lower)) and p.evaluate(p.optimum_x[None])[0] == 0.0
    assert p.optimum_cost == 0.0
    assert p.evaluate(p.upper[None])[0] == pytest.approx(6 * 0.75**2)


def test_shifted_sphere_optimum():
    from metaswarm.testing import ShiftedSphere

    p = ShiftedSphere(4, shift=2.0)
    assert np.array_equal(p.optimum_x, [2.0] * 4) and np.array_equal(p.lower, [-5.0] * 4) and np.array_equal(p.upper, [5.0] * 4)
    assert p.evaluate(np.zeros((1, 4)))[0] == 16.0 and p.optimum_cost == 0.0


def test_example_state_is_a_consistent_evaluated_swarm():
    from metaswarm.testing import example_state
    from metaswarm.testing.conformance import BoxSphere
    from metaswarm_pso import PersonalBest, PsoUpdate

    state, ctx = example_state(PsoUpdate(), providers=[PersonalBest])
    assert state.X.shape == (6, 3) and state.V.shape == (6, 3) and ctx.planned_iterations == 10
    assert np.all(np.abs(state.V) <= 0.1 * ctx.span) and (state.V < 0).any() and (state.V > 0).any()
    assert np.array_equal(state.costs, BoxSphere(3).evaluate(state.X))
    assert state.best_cost == state.costs.min() and np.array_equal(state.best_x, state.X[state.costs.argmin()])
    assert state.iteration == 3 and state.evaluations == 30
    assert {"X", "costs", "V", "pbest_X", "pbest_cost"} <= ctx.per_individual
    assert np.array_equal(state.pbest_X, state.X)  # made by the provider's setup
    again, _ = example_state(PsoUpdate(), providers=[PersonalBest])
    assert np.array_equal(again.X, state.X)
    other, _ = example_state(PsoUpdate(), providers=[PersonalBest], seed=1)
    assert not np.array_equal(other.X, state.X)


def test_example_state_runs_a_provider_step_for_fields_setup_does_not_make():
    from metaswarm.testing import example_state
    from metaswarm_de import DeSelection, DeTrial

    state, ctx = example_state(DeSelection(), n=5, d=2, providers=[DeTrial])
    assert state.parent_X.shape == (5, 2) and state.parent_cost.shape == (5,)
    assert np.all((state.X >= ctx.lower) & (state.X <= ctx.upper))  # the trials, clipped and evaluated
    assert {"parent_X", "parent_cost"} <= ctx.per_individual
    with pytest.raises(AssertionError, match=r"operator 'de_selection': no provider makes the state field\(s\)"):
        example_state(DeSelection(), providers=[])


# ------------------------------------------------------------------------------ more broken operators
class ListReturningOp(GoodOp):
    name = "list_returning"

    def step(self, state, ctx):
        return [state.X]


class WrongWidthInit(UniformInit):
    """Resizes the population but gives every individual one coordinate too many."""

    name = "wrong_width_init"

    def step(self, state, ctx):
        out = super().step(state, ctx)
        return {**out, "X": np.hstack([out["X"], out["X"][:, :1]])}


class EmptyInit(UniformInit):
    name = "empty_init"

    def step(self, state, ctx):
        return {k: v[:0] for k, v in super().step(state, ctx).items()}


class StaleHalving(Operator):
    """Halves the population but keeps the velocities of all individuals."""

    name = "stale_halving"
    provides = ("X", "costs")
    resizes_population = True

    def step(self, state, ctx):
        keep = np.argsort(state.costs)[: max(1, (len(state.X) + 1) // 2)]
        return {"X": state.X[keep] + 0.01 * ctx.rng.random((len(keep), state.X.shape[1])), "costs": state.costs[keep]}


class RowDroppingOp(GoodOp):
    """Changes the number of rows without declaring resizes_population."""

    name = "row_dropping"

    def step(self, state, ctx):
        return {"X": super().step(state, ctx)["X"][:-1] if len(state.X) > 1 else np.vstack([state.X, state.X])}


class NanOp(GoodOp):
    name = "nan_op"

    def step(self, state, ctx):
        X = super().step(state, ctx)["X"]
        X[0, 0] = np.nan
        return {"X": X}


class ClampingParamsOp(GoodOp):
    """Quietly replaces an out-of-range step by a valid one instead of refusing it."""

    name = "clamping_params"

    def __init__(self, **params):
        if "step" in params:
            params["step"] = max(params["step"], 1e-3)
        super().__init__(**params)


@pytest.mark.parametrize(
    "cls, message",
    [
        (ListReturningOp, "operator 'list_returning': step must return a mapping"),
        (WrongWidthInit, r"operator 'wrong_width_init': X has shape \(\d+, 4\), expected \(k >= 1, 3\)"),
        (EmptyInit, r"operator 'empty_init': X has shape \(0, 3\), expected \(k >= 1, 3\)"),
        (StaleHalving, r"operator 'stale_halving': resized the population but left per-individual field\(s\) \['V'\] at 6 rows"),
        (RowDroppingOp, r"operator 'row_dropping': field 'X' changed shape \(6, 3\) -> \(5, 3\)"),
        (NanOp, r"operator 'nan_op': produced non-finite positions \(n=6, d=3\)"),
        (ClampingParamsOp, "operator 'clamping_params': accepted step = 0, outside its declared range"),
    ],
)
def test_more_broken_operators_fail(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_operator(cls)


class Unnamed(MutatingOp):
    name = ""


class Unpicklable(GoodOp):
    name = "unpicklable"

    def __init__(self, **params):
        super().__init__(**params)
        self.callback = lambda x: x


def test_an_unpicklable_operator_fails_with_the_reason():
    with pytest.raises(AssertionError, match=r"operator 'unpicklable': does not survive pickling \(.*lambda"):
        check_operator(Unpicklable)


def test_an_unnamed_operator_is_reported_by_its_class_name():
    with pytest.raises(AssertionError, match="operator 'Unnamed': modified its input state"):
        check_operator(Unnamed)


def test_an_unpicklable_algorithm_fails_with_the_reason():
    def unpicklable():
        return Optimizer(Pipeline(Unpicklable(), Clip(), EVALUATE), population_size=5)

    with pytest.raises(AssertionError, match=r"algorithm 'unpicklable': does not survive pickling \(.*lambda"):
        check_algorithm(unpicklable)


def test_example_state_velocities_span_a_tenth_of_the_box_and_fields_follow_the_operator():
    from metaswarm.testing import example_state
    from metaswarm_pso import PersonalBest

    state, ctx = example_state(GoodOp(), n=400, d=3)
    assert np.all(np.abs(state.V).max(axis=0) > 0.09 * ctx.span) and np.all(np.abs(state.V) <= 0.1 * ctx.span)
    _, ctx = example_state(PersonalBest())  # no providers: the operator's own per-individual fields count
    assert {"X", "costs", "V", "pbest_X", "pbest_cost"} <= ctx.per_individual


def test_the_pattern_search_is_what_finds_a_slightly_misplaced_optimum():
    """Uniform sampling alone does not beat the stated optimum of SlightlyOffOptimum(6); the search does."""
    p = SlightlyOffOptimum(6)
    S = p.lower + np.random.default_rng(0).random((4000, 6)) * (p.upper - p.lower)
    assert p.evaluate(S).min() > p.optimum_cost
    from metaswarm.testing.conformance import _sample_and_polish

    x, f = _sample_and_polish(p, np.random.default_rng(0))
    assert f < 1e-8 and np.allclose(x, 0.5, atol=1e-4) and f == p.evaluate(x[None])[0]
