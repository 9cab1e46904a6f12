"""Named checks of a problem: one property each (see :mod:`metaswarm.testing`).

Every check is ``check_<property>(name, problem, ...)`` on a built
:class:`~metaswarm.core.problem.Problem`; ``n`` is the size of the first random sample, ``batch``
the size of the big batch (a few hundred rows, an odd number), ``seed`` the seed of both.
"""

from __future__ import annotations

import numpy as np

from metaswarm.constraints.model import Evaluation, as_evaluation, violation
from metaswarm.core.problem import Problem
from metaswarm.testing._checks import conformance_check
from metaswarm.testing._support import _sample_and_polish

_CLOSE = dict(rtol=1e-10, atol=1e-12, equal_nan=True)


def _box(problem: Problem):
    return np.asarray(problem.lower), np.asarray(problem.upper)


def _uniform(problem: Problem, rng: np.random.Generator, n: int) -> np.ndarray:
    lo, hi = _box(problem)
    return lo + rng.random((n, problem.dimension)) * (hi - lo)


def _values(problem: Problem, X: np.ndarray) -> np.ndarray:
    """What ``evaluate(X)`` returns as one float array: the costs ``(n,)``, or for a problem that
    declares constraints (C1) the costs beside the constraint values, ``(n, 1 + n_ieq + n_eq)``."""
    value = problem.evaluate(X)
    if not (problem.n_ieq or problem.n_eq):
        return value
    ev = as_evaluation(value, X.shape[0], problem.n_ieq, problem.n_eq, where=f"problem '{problem.name}': evaluate")
    return np.concatenate([ev.costs[:, None]] + [c for c in (ev.ineq, ev.eq) if c is not None], axis=1)


@conformance_check("problem")
def check_bounds_valid(name, problem):
    """Bounds of shape ``(d,)``, finite, ``lower < upper``, with a finite width."""
    lo, hi = _box(problem)
    d = problem.dimension
    assert lo.shape == hi.shape == (d,), f"problem '{name}': bounds have shapes {lo.shape}, {hi.shape}, expected ({d},)"
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi), f"problem '{name}': invalid bounds"
    with np.errstate(over="ignore"):
        assert np.all(np.isfinite(hi - lo)), f"problem '{name}': the width of the bounds overflows"


@conformance_check("problem")
def check_costs_shape_and_dtype(name, problem, n: int = 16, seed: int = 0):
    """``evaluate`` returns a float64 array of ``n`` costs for ``n`` rows, and ``(1,)`` for one row."""
    X = _uniform(problem, np.random.default_rng(seed), n)
    f = problem.evaluate(X)
    if problem.n_ieq or problem.n_eq:  # an Evaluation (C1): its shapes are checked by as_evaluation
        assert isinstance(f, Evaluation), f"problem '{name}' declares constraints: evaluate must return an Evaluation"
        _values(problem, X)
        f = np.asarray(f.costs)
    assert isinstance(f, np.ndarray) and f.shape == (n,), (
        f"problem '{name}': evaluate returned shape {getattr(f, 'shape', None)}, expected ({n},)"
    )
    assert np.issubdtype(f.dtype, np.floating), f"problem '{name}': costs must be floats, got {f.dtype}"
    assert f.dtype == np.float64, f"problem '{name}': costs must be float64 for float64 positions, got {f.dtype}"
    one = _values(problem, X[:1])
    assert one.shape[0] == 1 and one.shape[1:] == _values(problem, X).shape[1:], f"problem '{name}': a batch of one must give shape (1,)"


@conformance_check("problem")
def check_evaluate_leaves_input_alone(name, problem, n: int = 16, seed: int = 0):
    """``evaluate`` leaves the positions it is given as they are."""
    X = _uniform(problem, np.random.default_rng(seed), n)
    X_before = X.copy()
    _values(problem, X)
    assert np.array_equal(X, X_before), f"problem '{name}': evaluate modified its input"


@conformance_check("problem")
def check_evaluate_deterministic(name, problem, n: int = 16, seed: int = 0):
    """The same positions give the same costs when evaluated again."""
    X = _uniform(problem, np.random.default_rng(seed), n)
    assert np.array_equal(_values(problem, X), _values(problem, X), equal_nan=True), (
        f"problem '{name}': evaluate is not deterministic"
    )


def _big_batch(problem, seed: int, n: int, batch: int):
    rng = np.random.default_rng(seed)
    rng.random((n, problem.dimension))  # the first sample of the other checks: the batch follows it
    Xb = _uniform(problem, rng, batch)
    fb = _values(problem, Xb)
    return rng, Xb, fb


def _checked_batch(name, problem, seed, n, batch):
    rng, Xb, fb = _big_batch(problem, seed, n, batch)
    assert isinstance(fb, np.ndarray) and fb.shape[:1] == (batch,), (
        f"problem '{name}': evaluate of {batch} rows returned shape {getattr(fb, 'shape', None)}"
    )
    return rng, Xb, fb


@conformance_check("problem")
def check_batch_matches_rows(name, problem, n: int = 16, seed: int = 0, batch: int = 301):
    """A batch of ``batch`` rows gives the costs of the same rows evaluated one by one."""
    _, Xb, fb = _checked_batch(name, problem, seed, n, batch)
    rows = np.array([_values(problem, Xb[i : i + 1])[0] for i in range(batch)])
    bad = ~np.isclose(fb, rows, **_CLOSE)
    assert not bad.any(), (
        f"problem '{name}': batch evaluation differs from row-by-row (batch of {batch}, first at row "
        f"{int(np.argmax(bad.reshape(batch, -1).any(axis=1)))}: {fb[bad][0]!r} != {rows[bad][0]!r})"
    )


@conformance_check("problem")
def check_batch_prefixes(name, problem, n: int = 16, seed: int = 0, batch: int = 301):
    """Prefixes of odd sizes (3, 33, 99, ``batch − 2`` rows) give the costs of those rows in the big batch."""
    _, Xb, fb = _checked_batch(name, problem, seed, n, batch)
    for k in (3, 33, 99, batch - 2):
        if 0 < k <= batch:
            assert np.allclose(_values(problem, Xb[:k]), fb[:k], **_CLOSE), (
                f"problem '{name}': a batch of {k} rows gives other costs than the same rows in a batch of {batch}"
            )


@conformance_check("problem")
def check_batch_order(name, problem, n: int = 16, seed: int = 0, batch: int = 301):
    """``evaluate(X[perm]) == evaluate(X)[perm]``: a row's cost does not depend on its place in the batch."""
    rng, Xb, fb = _checked_batch(name, problem, seed, n, batch)
    perm = rng.permutation(batch)
    assert np.allclose(_values(problem, Xb[perm]), fb[perm], **_CLOSE), (
        f"problem '{name}': evaluate(X[perm]) != evaluate(X)[perm]: the cost of a row depends on its place in the batch"
    )


#: A constrained problem's point is feasible for the optimum checks when its violation (C2) is at most this.
FEASIBILITY_TOLERANCE = 1e-8


def _feasible_costs(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(costs, violation)`` of the rows of ``X``: for a problem that declares constraints (C1) the
    objective and the violation of C2, else the costs and zeros."""
    value = problem.evaluate(X)
    if not (problem.n_ieq or problem.n_eq):
        f = np.asarray(value, dtype=float)
        return f, np.zeros(f.shape)
    ev = as_evaluation(value, X.shape[0], problem.n_ieq, problem.n_eq, where=f"problem '{problem.name}': evaluate")
    return np.asarray(ev.costs, dtype=float), violation(ev)


class _FeasibleView:
    """A problem's box and, as its cost, the objective of the feasible rows (``inf`` elsewhere):
    what a constrained optimum must not be beaten on."""

    def __init__(self, problem: Problem):
        self.problem, self.lower, self.upper = problem, problem.lower, problem.upper

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        f, v = _feasible_costs(self.problem, X)
        return np.where(v <= FEASIBILITY_TOLERANCE, f, np.inf)


def _tolerance(problem) -> float:
    """One millionth of the cost scale (at least 1e-6)."""
    return 1e-6 * max(1.0, abs(problem.optimum_cost))


@conformance_check("problem", needs=("known_optimum",))
def check_optimum_has_stated_cost(name, problem):
    """The stated optimum lies in the box and costs the stated optimum cost (within a millionth of the
    scale); for a problem that declares constraints it is feasible and its objective is that cost."""
    lo, hi = _box(problem)
    x_opt = np.asarray(problem.optimum_x, dtype=float)
    assert x_opt.shape == (problem.dimension,), f"problem '{name}': optimum_x has shape {x_opt.shape}"
    assert np.all((x_opt >= lo) & (x_opt <= hi)), f"problem '{name}': the known optimum lies outside the bounds"
    f, v = _feasible_costs(problem, x_opt[None])
    assert v[0] <= FEASIBILITY_TOLERANCE, (
        f"problem '{name}': the known optimum is infeasible (violation {float(v[0])!r})"
    )
    value = float(f[0])
    assert abs(value - problem.optimum_cost) <= _tolerance(problem), (
        f"problem '{name}': cost at the known optimum is {value!r}, expected {problem.optimum_cost!r}"
    )


@conformance_check("problem", needs=("known_optimum",))
def check_optimum_not_beaten(name, problem, n: int = 16, seed: int = 0):
    """No point of a seeded search of the box beats the stated optimum cost by more than the tolerance
    (no feasible point, for a problem that declares constraints).

    The search: ``n`` uniform points, then a few hundred to a few thousand more, and a pattern
    search (vectorised, a few dozen rounds) from the best of them and from the stated optimum
    itself, so that an optimum that is only local, or slightly off, is found out.
    """
    tol = _tolerance(problem)
    rng = np.random.default_rng(seed)
    feasible = _FeasibleView(problem)
    f = feasible.evaluate(_uniform(problem, rng, n))
    assert np.all(np.nan_to_num(f, nan=np.inf) >= problem.optimum_cost - tol), (
        f"problem '{name}': a random {'feasible ' if problem.n_ieq or problem.n_eq else ''}point beats the known optimum"
    )
    x_found, f_found = _sample_and_polish(feasible, rng, extra_starts=np.asarray(problem.optimum_x, dtype=float)[None])
    assert f_found >= problem.optimum_cost - tol, (
        f"problem '{name}': the stated optimum {problem.optimum_cost!r} is not the minimum: sampling and a "
        f"local search found {f_found!r} (at {np.array2string(x_found, precision=4, threshold=8)})"
    )
