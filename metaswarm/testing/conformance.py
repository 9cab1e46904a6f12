"""The checks behind :mod:`metaswarm.testing` (see DESIGN: properties every plugin must pass)."""

from __future__ import annotations

import dataclasses
import math
import pickle
from collections.abc import Callable, Iterable
from typing import Any

import annotated_types
import numpy as np

from metaswarm.registry.entries import AlgorithmEntry
from metaswarm.base.errors import ConfigError
from metaswarm.core.operator import Operator
from metaswarm.core.optimizer import Optimizer
from metaswarm.core.problem import Problem
from metaswarm.core.state import RunContext, SwarmState
from metaswarm.core.termination import MaxEvaluations, MaxIterations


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


#: Bounds of the example box, one ``(lower, upper)`` pair per dimension, cycled. They differ in
#: width, offset and sign from one dimension to the next, so that an operator that uses one
#: dimension's bounds for another, or takes ``lower = −upper``, leaves the box.
EXAMPLE_BOUNDS = ((-2.0, 6.0), (10.0, 30.0), (-400.0, -100.0), (-0.5, 0.25))


class BoxSphere(Problem):
    """``Σ ((x − c)/w)²`` over a box whose bounds differ per dimension and sign (:data:`EXAMPLE_BOUNDS`).

    ``w`` is the box width per dimension and ``c`` the point at ``shift`` of the way from the
    lower to the upper bound (default ``0.7``: off the centre of the box).
    """

    name = "box_sphere"
    description = "sphere over a box whose bounds differ per dimension and sign"

    def __init__(self, dim: int = 3, shift: float = 0.7):
        lower = np.array([EXAMPLE_BOUNDS[j % len(EXAMPLE_BOUNDS)][0] for j in range(dim)])
        upper = np.array([EXAMPLE_BOUNDS[j % len(EXAMPLE_BOUNDS)][1] for j in range(dim)])
        centre = lower + shift * (upper - lower)
        super().__init__(lower, upper, optimum_cost=0.0, optimum_x=centre)
        self.centre, self.width = centre, upper - lower

    def evaluate(self, X):
        Z = (X - self.centre) / self.width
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

    The standard fields plus velocities come from a random evaluated swarm in the box of
    :class:`BoxSphere` (bounds that differ per dimension and sign); then the operator's own
    ``setup`` runs; fields it ``requires`` that are still missing are made by running the
    ``providers`` (operator classes whose ``provides`` cover them) and evaluating.
    """
    problem = problem or BoxSphere(d)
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


#: The fields of a :class:`RunContext` an operator reads but never changes (``rng`` advances).
_CONTEXT_FIELDS = ("lower", "upper", "span", "planned_iterations", "per_individual")


def _context_snapshot(ctx: RunContext) -> dict[str, Any]:
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in ((k, getattr(ctx, k)) for k in _CONTEXT_FIELDS)}


def _outside(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> str | None:
    """Where the first row of ``X`` outside ``[lower, upper]`` is, in words; ``None`` if all are inside."""
    bad = ~((X >= lower) & (X <= upper))
    if not bad.any():
        return None
    i, j = (int(v) for v in np.argwhere(bad)[0])
    return f"row {i}, dimension {j}: {X[i, j]!r} not in [{lower[j]!r}, {upper[j]!r}]"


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
    """Check an operator class on example states (:func:`example_state`) of several sizes,
    ``n = 1`` and ``d = 1`` included, in a box whose bounds differ per dimension and sign:

    - unknown hyperparameters and values outside their declared ranges are refused;
    - it survives pickling;
    - ``step`` modifies neither the state nor the context (``lower``, ``upper``, ``span``,
      ``planned_iterations``, ``per_individual``), and returns only fields it ``provides``,
      with their shapes and dtypes;
    - positions stay finite; a boundary handler (``keeps_in_bounds``) brings positions far
      outside the box into it, in every dimension;
    - the same state and seed give the same output, also when the same operator object steps
      again (no run state kept on the operator);
    - a stochastic operator's output changes with the seed of ``ctx.rng`` (its randomness comes
      from there); one that declares ``deterministic = True`` gives the same output for any seed.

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
    try:
        clone = pickle.loads(pickle.dumps(op))
    except Exception as exc:
        raise AssertionError(f"operator '{name}': does not survive pickling ({type(exc).__name__}: {exc})") from None
    assert clone == op, f"operator '{name}': does not survive pickling (the copy differs)"

    for n, d in ((6, 3), (1, 3), (5, 1), (1, 1), (7, 4)):
        state, ctx = example_state(op, n, d, seed=7, providers=providers)
        before, ctx_before = _snapshot(state), _context_snapshot(ctx)
        out = op.step(state, ctx)
        assert isinstance(out, dict) or hasattr(out, "items"), f"operator '{name}': step must return a mapping"
        after = _snapshot(state)
        for key in before:
            assert key in after and _same(before[key], after[key]), (
                f"operator '{name}': modified its input state (field '{key}', n={n}, d={d}); return new values instead"
            )
        for key, value in ctx_before.items():
            assert _same(value, getattr(ctx, key)), (
                f"operator '{name}': modified the run context (ctx.{key}, n={n}, d={d}); the context is read-only"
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
            Xb = op.step(_wild(state, ctx), ctx)["X"]
            where = _outside(Xb, ctx.lower, ctx.upper)
            assert where is None, f"operator '{name}': left positions outside the box ({where}; n={n}, d={d})"

        # determinism: same state, same seed -> same output, also from the same object stepping again
        s1, c1 = example_state(op, n, d, seed=11, providers=providers)
        s2, c2 = example_state(op, n, d, seed=11, providers=providers)
        o1, o2 = op.step(s1, c1), op.step(s2, c2)
        assert set(o1) == set(o2) and all(_same(o1[k_], o2[k_]) for k_ in o1), (
            f"operator '{name}': the same seed gave different output (n={n}, d={d}); draw random numbers only "
            f"from ctx.rng and keep run state in the SwarmState, not on the operator"
        )

    # randomness from ctx.rng: the same state under two seeds
    state, ctx = example_state(op, 6, 3, seed=13, providers=providers)
    if operator_cls.keeps_in_bounds:
        state = _wild(state, ctx)  # inside the box a boundary handler has nothing to draw
    rngs = [np.random.default_rng(seed) for seed in (101, 202)]
    untouched = rngs[0].bit_generator.state
    outs = [op.step(state, dataclasses.replace(ctx, rng=rng)) for rng in rngs]
    same = set(outs[0]) == set(outs[1]) and all(_same(outs[0][k_], outs[1][k_]) for k_ in outs[0])
    drew = rngs[0].bit_generator.state != untouched  # it draws from ctx.rng (used or not in this state)
    if operator_cls.deterministic:
        assert same and not drew, (
            f"operator '{name}': declares deterministic = True but its output changes with the seed of ctx.rng"
            if not same else f"operator '{name}': declares deterministic = True but draws from ctx.rng"
        )
    else:
        # output independent of the seed is fine only where the operator drew from ctx.rng and its
        # randomness is conditional on the state (a restart that is not due, a redraw not needed)
        assert not same or drew, (
            f"operator '{name}': its output does not depend on the seed of ctx.rng and it draws nothing from it; "
            f"draw every random number from ctx.rng, or declare deterministic = True if it draws none"
        )


def _wild(state: SwarmState, ctx: RunContext) -> SwarmState:
    """``state`` with its positions moved by up to 1.5 box widths, in every dimension: many of
    them land beyond one bound or the other."""
    wild = state.copy()
    rng = np.random.default_rng(99)
    wild.update({"X": state.X + 3.0 * ctx.span * (rng.random(state.X.shape) - 0.5)})
    return wild


# ------------------------------------------------------------------------------------- algorithms
def _drive_by_hand(optimizer: Optimizer, problem: Problem, termination, seed: int, name: str = ""):
    """Run ``optimizer`` by ask/tell; unless it declares ``may_leave_box``, every asked point must lie in the box."""
    optimizer.start(problem, termination, seed)
    check_box = not getattr(optimizer, "may_leave_box", False)
    while not optimizer.done:
        X = optimizer.ask()
        if check_box:
            where = _outside(X, problem.lower, problem.upper)
            assert where is None, (
                f"algorithm '{name}': asked for a point outside the box ({where}; iteration "
                f"{optimizer.state.iteration}); put a boundary operator (clip) after every step that moves "
                f"positions, or build the Optimizer with may_leave_box=True"
            )
        optimizer.tell(problem.evaluate(X))
    return optimizer.result()


def check_algorithm(
    entry: AlgorithmEntry | Callable[[], Optimizer],
    params: dict[str, Any] | None = None,
    *,
    budgets: Iterable[int] = (157, 1000),
    convergence_evaluations: int = 10_000,
) -> None:
    """Check an algorithm:

    - it pickles; it spends exactly its FE budget (or stops at the planned end of its schedule
      within it); the best-so-far never gets worse and is the cost of the reported best ``x``;
    - every point it asks lies in the box (a box whose bounds differ per dimension and sign),
      unless the optimizer declares ``may_leave_box``;
    - one seed gives identical results (best-so-far, history and final swarm) from two new
      optimizers, from the same optimizer object run twice, driven by ask/tell by hand, and
      resumed from a checkpoint taken mid-run (operators keep no hidden state);
    - it makes progress toward the optimum of a shifted sphere, not toward the box centre.
    """
    if isinstance(entry, AlgorithmEntry):
        name = entry.name
        make = lambda: entry.create(**(params or {}))  # noqa: E731
    else:
        name = getattr(entry, "__name__", "algorithm")
        make = entry
    problem = ShiftedSphere(5, shift=3.0)
    opt = make()
    try:
        clone = pickle.loads(pickle.dumps(opt))
    except Exception as exc:
        raise AssertionError(f"algorithm '{name}': does not survive pickling ({type(exc).__name__}: {exc})") from None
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

    box = BoxSphere(5)
    _drive_by_hand(make(), box, MaxEvaluations(1000), seed=9, name=name)

    term = MaxIterations(7)
    runs = []
    for _ in range(2):
        opt = make()
        runs.append((opt.run(problem, term, seed=42), opt.state.X.copy()))
    (a, a_X), (b, b_X) = runs
    # the final swarm too: the best-so-far alone can coincide when no step improves on the start
    assert a == b and np.array_equal(a_X, b_X), f"algorithm '{name}': the same seed gave different results"
    again = opt.run(problem, term, seed=42)
    assert again == a and np.array_equal(opt.state.X, a_X), (
        f"algorithm '{name}': the same optimizer object run twice with one seed gave different results "
        f"(best {a.best_cost:.6g}, then {again.best_cost:.6g}); keep run state in the SwarmState (an operator's "
        f"setup), not on the operator or optimizer objects"
    )
    by_hand = make()
    c = _drive_by_hand(by_hand, problem, term, seed=42, name=name)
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
def check_problem(problem: Problem, n: int = 16, seed: int = 0, batch: int = 301) -> None:
    """Check a problem:

    - bounds of shape ``(d,)``, finite, ``lower < upper``, with a finite width;
    - ``evaluate`` returns ``n`` floats for ``n`` rows, leaves its input as it is and gives the
      same costs when called again;
    - costs do not depend on the batch: a batch of ``batch`` rows (a few hundred, an odd number)
      equals row-by-row evaluation, its prefixes of odd sizes, and its rows in another order
      (``evaluate(X[perm]) == evaluate(X)[perm]``);
    - where an optimum is stated: it lies in the box, has the stated cost, and neither uniform
      samples nor a short local search from the best of them (a vectorised pattern search)
      find a lower cost.
    """
    name = problem.name
    lo, hi = np.asarray(problem.lower), np.asarray(problem.upper)
    d = problem.dimension
    assert lo.shape == hi.shape == (d,), f"problem '{name}': bounds have shapes {lo.shape}, {hi.shape}, expected ({d},)"
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi), f"problem '{name}': invalid bounds"
    with np.errstate(over="ignore"):
        assert np.all(np.isfinite(hi - lo)), f"problem '{name}': the width of the bounds overflows"
    rng = np.random.default_rng(seed)
    X = lo + rng.random((n, d)) * (hi - lo)
    X_before = X.copy()
    f = problem.evaluate(X)
    assert isinstance(f, np.ndarray) and f.shape == (n,), f"problem '{name}': evaluate returned shape {getattr(f, 'shape', None)}, expected ({n},)"
    assert np.issubdtype(f.dtype, np.floating), f"problem '{name}': costs must be floats, got {f.dtype}"
    assert np.array_equal(X, X_before), f"problem '{name}': evaluate modified its input"
    assert np.array_equal(problem.evaluate(X), f), f"problem '{name}': evaluate is not deterministic"
    one = problem.evaluate(X[:1])
    assert one.shape == (1,), f"problem '{name}': a batch of one must give shape (1,)"

    # batches of a few hundred rows and of odd sizes, rows in another order
    close = dict(rtol=1e-10, atol=1e-12, equal_nan=True)
    Xb = lo + rng.random((batch, d)) * (hi - lo)
    fb = problem.evaluate(Xb)
    assert isinstance(fb, np.ndarray) and fb.shape == (batch,), (
        f"problem '{name}': evaluate of {batch} rows returned shape {getattr(fb, 'shape', None)}"
    )
    rows = np.array([problem.evaluate(Xb[i : i + 1])[0] for i in range(batch)])
    bad = ~np.isclose(fb, rows, **close)
    assert not bad.any(), (
        f"problem '{name}': batch evaluation differs from row-by-row (batch of {batch}, first at row "
        f"{int(np.argmax(bad))}: {fb[bad][0]!r} != {rows[bad][0]!r})"
    )
    for k in (3, 33, 99, batch - 2):
        if 0 < k <= batch:
            assert np.allclose(problem.evaluate(Xb[:k]), fb[:k], **close), (
                f"problem '{name}': a batch of {k} rows gives other costs than the same rows in a batch of {batch}"
            )
    perm = rng.permutation(batch)
    assert np.allclose(problem.evaluate(Xb[perm]), fb[perm], **close), (
        f"problem '{name}': evaluate(X[perm]) != evaluate(X)[perm]: the cost of a row depends on its place in the batch"
    )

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
        x_found, f_found = _sample_and_polish(problem, rng)
        assert f_found >= problem.optimum_cost - tol, (
            f"problem '{name}': the stated optimum {problem.optimum_cost!r} is not the minimum: sampling and a "
            f"local search found {f_found!r} (at {np.array2string(x_found, precision=4, threshold=8)})"
        )


def _sample_and_polish(problem: Problem, rng: np.random.Generator, starts: int = 4, rounds: int = 60):
    """The lowest cost found by uniform sampling and a short pattern search from the best samples.

    The pattern search moves each start to the best of its ``2·d`` neighbours ``x ± h·e_j``
    (clipped to the box) while that improves, halving ``h`` (from a tenth of the box width) when
    none does; every round is one batch evaluation.
    """
    lo, hi = np.asarray(problem.lower, dtype=float), np.asarray(problem.upper, dtype=float)
    d = lo.shape[0]
    samples = min(4000, max(400, 100 * d))
    S = lo + rng.random((samples, d)) * (hi - lo)
    fs = problem.evaluate(S)
    fs = np.where(np.isnan(fs), np.inf, fs)
    best = np.argsort(fs, kind="stable")[:starts]
    P, fp = S[best], fs[best]
    h = np.broadcast_to(0.1 * (hi - lo), P.shape).copy()
    steps = np.concatenate([np.eye(d), -np.eye(d)])  # (2d, d)
    for _ in range(rounds):
        trials = np.clip(P[:, None, :] + steps[None] * h[:, None, :], lo, hi)  # (k, 2d, d)
        ft = problem.evaluate(trials.reshape(-1, d)).reshape(P.shape[0], 2 * d)
        ft = np.where(np.isnan(ft), np.inf, ft)
        j = ft.argmin(axis=1)
        fj = ft[np.arange(P.shape[0]), j]
        better = fj < fp
        P = np.where(better[:, None], trials[np.arange(P.shape[0]), j], P)
        fp = np.where(better, fj, fp)
        h = np.where(better[:, None], h, 0.5 * h)
    i = int(fp.argmin())
    return P[i], float(fp[i])
