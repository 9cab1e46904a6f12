"""The checks behind :mod:`metaswarm.testing` (see DESIGN: properties every plugin must pass)."""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable, Iterable
from typing import Any

import annotated_types
import numpy as np

from ..entries import AlgorithmEntry
from ..errors import ConfigError
from ..operator import Operator
from ..optimizer import Optimizer
from ..problem import Problem
from ..state import RunContext, SwarmState
from ..termination import MaxEvaluations, MaxIterations


class ShiftedSphere(Problem):
    """``Σ (x − s)²`` on ``[-5, 5]^d`` with the optimum at ``s`` (default ``0.6`` in every coordinate·ub)."""

    name = "shifted_sphere"
    description = "sphere with its optimum moved away from the centre"

    def __init__(self, dim: int = 5, shift: float = 3.0):
        super().__init__(np.full(dim, -5.0), np.full(dim, 5.0), optimum_cost=0.0, optimum_x=np.full(dim, shift))
        self.shift = np.full(dim, float(shift))

    def evaluate(self, X):
        Z = X - self.shift
        return np.einsum("ij,ij->i", Z, Z)


# ------------------------------------------------------------------------------------- operators
def _standard_state(n: int, d: int, ctx: RunContext, problem: Problem) -> SwarmState:
    X = ctx.lower + ctx.rng.random((n, d)) * ctx.span
    V = (2 * ctx.rng.random((n, d)) - 1) * 0.1 * ctx.span
    costs = problem.evaluate(X)
    i = int(np.argmin(costs))
    return SwarmState(X=X, V=V, costs=costs, best_x=X[i].copy(), best_cost=float(costs[i]), iteration=3, evaluations=5 * n)


def example_state(
    operator: Operator,
    n: int = 6,
    d: int = 3,
    seed: int = 0,
    providers: Iterable[type[Operator]] = (),
    problem: Problem | None = None,
) -> tuple[SwarmState, RunContext]:
    """A realistic state on which ``operator`` can step, and its context.

    The standard fields plus velocities come from a random evaluated swarm; then the
    operator's own ``setup`` runs; fields it ``requires`` that are still missing are made by
    running the ``providers`` (operator classes whose ``provides`` cover them) and evaluating.
    """
    problem = problem or ShiftedSphere(d, shift=1.0)
    per_individual = {"X", "costs", "V"}.union(operator.per_individual, *(p.per_individual for p in providers))
    ctx = RunContext(problem.lower.copy(), problem.upper.copy(), np.random.default_rng(seed), planned_iterations=10,
                     per_individual=frozenset(per_individual))
    state = _standard_state(n, d, ctx, problem)
    missing = [f for f in operator.requires if f not in state]
    for provider_cls in providers:
        if not missing:
            break
        if not set(missing) & (set(provider_cls.provides) | set(provider_cls.setup_provides)):
            continue
        provider = provider_cls()
        extra = provider.setup(state, ctx)
        if extra:
            state.update(extra)
        if set(missing) - set(state.fields()):
            state.update(provider.step(state, ctx))
            state.update({"X": np.clip(state.X, ctx.lower, ctx.upper)})
            state.update({"costs": problem.evaluate(state.X)})
        missing = [f for f in operator.requires if f not in state]
    extra = operator.setup(state, ctx)
    if extra:
        state.update(extra)
    missing = [f for f in operator.requires if f not in state]
    if missing:
        raise AssertionError(
            f"operator '{operator.name}': no provider makes the state field(s) {missing} it requires"
        )
    return state, ctx


def _snapshot(state: SwarmState) -> dict[str, Any]:
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state.fields().items()}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    try:
        return bool(a == b) or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))
    except Exception:
        return a is b


def _violating_values(field_info) -> list[Any]:
    """Values that break the numeric constraints of a pydantic field (gt/ge/lt/le)."""
    bad: list[Any] = []
    for meta in field_info.metadata:
        if isinstance(meta, annotated_types.Gt):
            bad.append(meta.gt)
        elif isinstance(meta, annotated_types.Ge):
            bad.append(meta.ge - 1 if isinstance(meta.ge, int) else meta.ge - 1e-3)
        elif isinstance(meta, annotated_types.Lt):
            bad.append(meta.lt)
        elif isinstance(meta, annotated_types.Le):
            bad.append(meta.le + 1 if isinstance(meta.le, int) else meta.le + 1e-3)
    return bad


def check_operator(
    operator_cls: type[Operator],
    params: dict[str, Any] | None = None,
    providers: Iterable[type[Operator]] = (),
) -> None:
    """Check an operator class: hyperparameter validation, pickling, purity, shapes, determinism,
    bounds (for boundary handlers), and that it works for ``n = 1`` and ``d = 1``.

    ``providers`` are operator classes that can make the state fields it ``requires``
    (for the project's own suite: every registered operator).
    """
    name = operator_cls.name or operator_cls.__name__
    params = dict(params or {})
    providers = tuple(providers)
    op = operator_cls(**params)

    # rejects bad hyperparameters
    try:
        operator_cls(**params, no_such_hyperparameter_=1)
    except ConfigError:
        pass
    else:
        raise AssertionError(f"operator '{name}': accepted an unknown hyperparameter")
    for field, info in operator_cls.Params.model_fields.items():
        for value in _violating_values(info):
            try:
                operator_cls(**{**params, field: value})
            except ConfigError:
                continue
            raise AssertionError(f"operator '{name}': accepted {field} = {value!r}, outside its declared range")

    # pickles
    clone = pickle.loads(pickle.dumps(op))
    assert clone == op, f"operator '{name}': does not survive pickling"

    for n, d in ((6, 3), (1, 3), (5, 1), (1, 1)):
        state, ctx = example_state(op, n, d, seed=7, providers=providers)
        before = _snapshot(state)
        out = op.step(state, ctx)
        assert isinstance(out, dict) or hasattr(out, "items"), f"operator '{name}': step must return a mapping"
        after = _snapshot(state)
        for key in before:
            assert key in after and _same(before[key], after[key]), (
                f"operator '{name}': modified its input state (field '{key}', n={n}, d={d}); return new values instead"
            )
        allowed = set(operator_cls.provides) | set(operator_cls.setup_provides)
        if operator_cls.resizes_population:
            allowed |= ctx.per_individual
        undeclared = set(out) - allowed
        assert not undeclared, f"operator '{name}': returned field(s) {sorted(undeclared)} not listed in 'provides'"
        X_new = out.get("X", state.X)
        if operator_cls.resizes_population:
            assert X_new.ndim == 2 and X_new.shape[1] == d and X_new.shape[0] >= 1, (
                f"operator '{name}': X has shape {X_new.shape}, expected (k >= 1, {d})"
            )
        k = X_new.shape[0]
        if operator_cls.resizes_population and k != n:
            stale = [f for f in ctx.per_individual if f in before and f not in out and isinstance(before[f], np.ndarray)]
            assert not stale, f"operator '{name}': resized the population but left per-individual field(s) {stale} at {n} rows"
        for key, value in out.items():
            if key in before and isinstance(before[key], np.ndarray) and isinstance(value, np.ndarray):
                old = before[key]
                expected = old.shape
                if operator_cls.resizes_population and key in ctx.per_individual:
                    expected = (k,) + old.shape[1:]
                assert value.shape == expected, f"operator '{name}': field '{key}' changed shape {old.shape} -> {value.shape}"
                assert value.dtype == old.dtype, f"operator '{name}': field '{key}' changed dtype {old.dtype} -> {value.dtype}"
        assert np.all(np.isfinite(X_new)), f"operator '{name}': produced non-finite positions (n={n}, d={d})"
        if operator_cls.keeps_in_bounds:
            wild = state.copy()
            wild.update({"X": state.X + 3.0 * ctx.span * (ctx.rng.random(state.X.shape) - 0.5)})
            Xb = op.step(wild, ctx)["X"]
            assert np.all((Xb >= ctx.lower) & (Xb <= ctx.upper)), f"operator '{name}': left positions outside the box"

        # determinism: same state, same seed -> same output
        s1, c1 = example_state(op, n, d, seed=11, providers=providers)
        s2, c2 = example_state(op, n, d, seed=11, providers=providers)
        o1, o2 = op.step(s1, c1), op.step(s2, c2)
        assert set(o1) == set(o2) and all(_same(o1[k_], o2[k_]) for k_ in o1), (
            f"operator '{name}': the same seed gave different output"
        )


# ------------------------------------------------------------------------------------- algorithms
def _drive_by_hand(optimizer: Optimizer, problem: Problem, termination, seed: int):
    optimizer.start(problem, termination, seed)
    while not optimizer.done:
        X = optimizer.ask()
        optimizer.tell(problem.evaluate(X.copy()))
    return optimizer.result()


def check_algorithm(
    entry: AlgorithmEntry | Callable[[], Optimizer],
    params: dict[str, Any] | None = None,
    *,
    budgets: Iterable[int] = (157, 1000),
    convergence_evaluations: int = 10_000,
) -> None:
    """Check an algorithm: exact FE budget, monotone best-so-far, determinism, ask/tell equals
    run, resuming from a checkpoint equals the uninterrupted run, and progress toward the
    optimum of a shifted sphere (not toward the box centre).
    """
    if isinstance(entry, AlgorithmEntry):
        name = entry.name
        make = lambda: entry.create(**(params or {}))  # noqa: E731
    else:
        name = getattr(entry, "__name__", "algorithm")
        make = entry
    problem = ShiftedSphere(5, shift=3.0)
    opt = make()
    clone = pickle.loads(pickle.dumps(opt))
    assert isinstance(clone, Optimizer), f"algorithm '{name}': does not survive pickling"

    for budget in budgets:
        r = make().run(problem, MaxEvaluations(budget), seed=3)
        if r.stop_reason == "schedule_complete":  # a schedule with a fixed end may leave FEs unspent (A18)
            assert r.evaluations <= budget, f"algorithm '{name}': used {r.evaluations} FEs of a budget of {budget}"
        else:
            assert r.stop_reason == "max_evaluations", f"algorithm '{name}': stopped by {r.stop_reason!r} before its budget"
            assert r.evaluations == budget, f"algorithm '{name}': used {r.evaluations} FEs of a budget of {budget}"
        hist = r.history_best
        assert np.all(np.diff(hist) <= 0), f"algorithm '{name}': best-so-far got worse during the run"
        assert np.all(np.diff(r.history_evaluations) >= 0), f"algorithm '{name}': FE history not monotone"
        assert r.history_evaluations[-1] == r.evaluations
        assert math.isclose(float(problem.evaluate(r.best_x[None])[0]), r.best_cost, rel_tol=1e-12, abs_tol=1e-12), (
            f"algorithm '{name}': reported best cost does not match its best x"
        )
        assert np.all((r.best_x >= problem.lower) & (r.best_x <= problem.upper)), f"algorithm '{name}': best x outside the box"

    term = MaxIterations(7)
    runs = []
    for _ in range(2):
        opt = make()
        runs.append((opt.run(problem, term, seed=42), opt.state.X.copy()))
    (a, a_X), (b, b_X) = runs
    # the final swarm too: the best-so-far alone can coincide when no step improves on the start
    assert a == b and np.array_equal(a_X, b_X), f"algorithm '{name}': the same seed gave different results"
    by_hand = make()
    c = _drive_by_hand(by_hand, problem, term, seed=42)
    assert c == a and np.array_equal(by_hand.state.X, a_X), f"algorithm '{name}': ask/tell by hand differs from run()"
    # checkpoint at iteration 3, resume: the uninterrupted run (operators keep no hidden state)
    interrupted, saved = make(), []
    interrupted.run(problem, term, seed=42,
                    callbacks=[lambda st, ctx: saved.append(interrupted.checkpoint()) if st.iteration == 3 else None])
    resumed = make()
    d = resumed.run(problem, term, resume=saved[0])
    assert d == a and np.array_equal(resumed.state.X, a_X), (
        f"algorithm '{name}': a run resumed from its checkpoint differs from the uninterrupted run"
    )

    r = make().run(problem, MaxEvaluations(convergence_evaluations), seed=5)
    initial = r.history_best[0]
    assert r.best_cost <= 0.5 * initial, (
        f"algorithm '{name}': no progress on a shifted sphere ({initial:.3g} -> {r.best_cost:.3g} in {r.evaluations} FEs)"
    )
    to_optimum = np.linalg.norm(r.best_x - problem.optimum_x)
    to_centre = np.linalg.norm(r.best_x - 0.5 * (problem.lower + problem.upper))
    assert to_optimum < to_centre, f"algorithm '{name}': drifts to the centre of the box instead of the shifted optimum"


# ------------------------------------------------------------------------------------- problems
def check_problem(problem: Problem, n: int = 16, seed: int = 0) -> None:
    """Check a problem: valid bounds, batch evaluation equals row by row, purity, determinism,
    output shape and dtype, and the known optimum has the known value.
    """
    name = problem.name
    lo, hi = np.asarray(problem.lower), np.asarray(problem.upper)
    d = problem.dimension
    assert lo.shape == hi.shape == (d,), f"problem '{name}': bounds have shapes {lo.shape}, {hi.shape}, expected ({d},)"
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi), f"problem '{name}': invalid bounds"
    rng = np.random.default_rng(seed)
    X = lo + rng.random((n, d)) * (hi - lo)
    X_before = X.copy()
    f = problem.evaluate(X)
    assert isinstance(f, np.ndarray) and f.shape == (n,), f"problem '{name}': evaluate returned shape {getattr(f, 'shape', None)}, expected ({n},)"
    assert np.issubdtype(f.dtype, np.floating), f"problem '{name}': costs must be floats, got {f.dtype}"
    assert np.array_equal(X, X_before), f"problem '{name}': evaluate modified its input"
    rows = np.array([problem.evaluate(X[i : i + 1])[0] for i in range(n)])
    assert np.allclose(f, rows, rtol=1e-10, atol=1e-12), f"problem '{name}': batch evaluation differs from row-by-row"
    assert np.array_equal(problem.evaluate(X), f), f"problem '{name}': evaluate is not deterministic"
    one = problem.evaluate(X[:1])
    assert one.shape == (1,), f"problem '{name}': a batch of one must give shape (1,)"
    if problem.optimum_x is not None and problem.optimum_cost is not None:
        x_opt = np.asarray(problem.optimum_x, dtype=float)
        assert x_opt.shape == (d,), f"problem '{name}': optimum_x has shape {x_opt.shape}"
        assert np.all((x_opt >= lo) & (x_opt <= hi)), f"problem '{name}': the known optimum lies outside the bounds"
        value = float(problem.evaluate(x_opt[None])[0])
        tol = 1e-6 * max(1.0, abs(problem.optimum_cost))
        assert abs(value - problem.optimum_cost) <= tol, (
            f"problem '{name}': cost at the known optimum is {value!r}, expected {problem.optimum_cost!r}"
        )
        assert np.all(f >= problem.optimum_cost - tol), f"problem '{name}': a random point beats the known optimum"
