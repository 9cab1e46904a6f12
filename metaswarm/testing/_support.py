"""What the conformance checks share: example problems and states, comparisons, searches."""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Iterable
from typing import Any, Literal

import annotated_types
import numpy as np

from metaswarm.core.operator import Operator
from metaswarm.core.optimizer import Optimizer
from metaswarm.core.problem import Problem
from metaswarm.core.state import RunContext, SwarmState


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
    if not np.isfinite(costs[i]):  # no finite cost yet: the engine has no best-so-far (A1)
        return SwarmState(X=X, V=V, costs=costs, best_x=None, best_cost=math.inf, iteration=3, evaluations=5 * n)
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
    ``providers`` (operator classes whose ``provides`` cover them) and evaluating. Where the
    state then holds costs kept aside (``parent_cost``, ``pbest_cost``), the first new row ties
    its kept row exactly, as on a plateau, so a tie rule shows.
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
    for kept in ("parent_cost", "pbest_cost"):  # a plateau: one new row ties the row it is compared with
        side = getattr(state, kept, None)
        if side is not None and np.shape(side) == np.shape(state.costs) and n > 1:
            costs = np.array(state.costs, dtype=float)
            costs[0] = side[0]
            state.update({"costs": costs})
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


def _sample_and_polish(problem: Problem, rng: np.random.Generator, starts: int = 4, rounds: int = 60, extra_starts=None):
    """The lowest cost found by uniform sampling and a short pattern search from the best samples.

    The pattern search moves each start to the best of its ``2·d`` neighbours ``x ± h·e_j``
    (clipped to the box) while that improves, halving ``h`` (from a tenth of the box width) when
    none does; every round is one batch evaluation. ``extra_starts`` (rows) start a search too.
    """
    lo, hi = np.asarray(problem.lower, dtype=float), np.asarray(problem.upper, dtype=float)
    d = lo.shape[0]
    samples = min(4000, max(400, 100 * d))
    S = lo + rng.random((samples, d)) * (hi - lo)
    fs = problem.evaluate(S)
    fs = np.where(np.isnan(fs), np.inf, fs)
    best = np.argsort(fs, kind="stable")[:starts]
    P, fp = S[best], fs[best]
    if extra_starts is not None and len(extra_starts):
        extra = np.clip(np.asarray(extra_starts, dtype=float), lo, hi)
        fe = problem.evaluate(extra)
        P, fp = np.vstack([P, extra]), np.concatenate([fp, np.where(np.isnan(fe), np.inf, fe)])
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


class Infeasible(BoxSphere):
    """Every point costs ``inf``: a swarm with no finite cost and so no best-so-far yet."""

    name = "infeasible"
    description = "every point costs inf"

    def evaluate(self, X):
        return np.full(X.shape[0], np.inf)


def _numeric_bounds(field_info) -> tuple[float, bool, float, bool]:
    """``(low, low_inclusive, high, high_inclusive)`` of a pydantic field's gt/ge/lt/le."""
    low, low_in, high, high_in = -math.inf, True, math.inf, True
    for meta in field_info.metadata:
        if isinstance(meta, annotated_types.Gt):
            low, low_in = meta.gt, False
        elif isinstance(meta, annotated_types.Ge):
            low, low_in = meta.ge, True
        elif isinstance(meta, annotated_types.Lt):
            high, high_in = meta.lt, False
        elif isinstance(meta, annotated_types.Le):
            high, high_in = meta.le, True
    return low, low_in, high, high_in


def _other_values(field_info) -> list[Any]:
    """Candidate values other than a field's default, for the checks that a parameter acts.

    Literal choices and the other boolean first; for numbers, values far from the default
    towards each end of the declared range (``ge=0``: 0; no upper bound: 100 times the default),
    so that a threshold parameter (a restart criterion) visibly acts. Candidates may still be
    refused by the model (a validator of its own): the caller validates them.
    """
    default = field_info.default
    annotation = field_info.annotation
    args = typing.get_args(annotation)
    is_union = typing.get_origin(annotation) in (typing.Union, types.UnionType)
    kinds = [a for a in (args if is_union else (annotation,)) if a is not type(None)]
    out: list[Any] = []
    if default is not None and is_union and any(a is type(None) for a in args):
        out.append(None)
    for kind in kinds:
        if typing.get_origin(kind) is Literal:
            out.extend(v for v in typing.get_args(kind) if v != default)
        elif kind is bool:
            out.append(not default)
        elif kind in (int, float):
            low, low_in, high, high_in = _numeric_bounds(field_info)
            base = default if isinstance(default, (int, float)) and not isinstance(default, bool) else (
                low + 1 if math.isfinite(low) else 1)
            candidates = []
            if math.isfinite(high):
                candidates.append(high if high_in else (high - 1 if kind is int else base + 0.9 * (high - base)))
            else:
                candidates.append(base * 100 if base > 0 else base + 100)
            if math.isfinite(low):
                candidates.append(low if low_in else (low + 1 if kind is int else low + 0.1 * (base - low)))
            else:
                candidates.append(base / 100 if base > 0 else base - 100)
            candidates.append(base * 2 if base else 1)
            for c in candidates:
                c = int(round(c)) if kind is int else float(c)
                if c != default and c not in out:
                    out.append(c)
    return out
