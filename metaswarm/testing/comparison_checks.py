"""Conformance check of spec C9: an operator that compares or ranks rows does so through ``ctx.rule``.

:func:`check_ranks_through_rule` probes an operator (or every operator of an algorithm) with a
population whose cheapest rows are infeasible:

1. **Through the rule.** Under the feasibility rules (C6) the operator must act exactly as it
   does, with the same random draws, under the plain cost rule on a copy of the population in
   which every cost is replaced by one in the same feasibility order (a feasible row keeps its
   cost, an infeasible one costs more than every feasible row, more the more it violates). An
   operator that ranks by raw costs picks the cheap infeasible rows instead and acts otherwise:
   a personal best moves to an infeasible row over a feasible one, a landmark half keeps
   infeasible rows, a greedy selection drops the feasible parent, a predator starts from the
   wrong pigeon.
2. **The declaration.** An operator declaring ``compares_rows = True`` must act differently
   under the feasibility rules and under the cost rule on the same population (so the probe
   reached its comparison); one that does not declare it must pass probe 1 too (it compares no rows).

Each failure raises :class:`AssertionError` naming the operator, the probe and the fields that differ.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from metaswarm.constraints.methods import FeasibilityRule
from metaswarm.constraints.rule import ComparisonRule
from metaswarm.core.operator import Operator
from metaswarm.core.optimizer import Optimizer
from metaswarm.core.state import RunContext, SwarmState

#: Rows of the probe population, and which of them are infeasible (the three cheapest).
N_ROWS = 8
INFEASIBLE = np.array([5, 1, 6])
#: (cost field, violation field) pairs a state may hold.
PAIRS = (("costs", "violation"), ("pbest_cost", "pbest_violation"), ("parent_cost", "parent_violation"))
SEED = 20240611


def probe_states(d: int = 2) -> tuple[SwarmState, SwarmState]:
    """``(constrained, substitute)``: a population whose cheapest rows are infeasible (with personal
    bests and parents that are feasible and dearer), and the same population with every
    ``(cost, violation)`` pair replaced by a cost in the same feasibility order and no violations."""
    rng = np.random.default_rng(SEED)
    n = N_ROWS
    costs = 1.0 + np.arange(n, dtype=float)  # feasible rows: 1, 2, ...
    violation = np.zeros(n)
    costs[INFEASIBLE] = [0.1, 0.2, 0.3]
    violation[INFEASIBLE] = [3.0, 1.0, 2.0]
    side_cost = 10.0 + np.arange(n, dtype=float)  # personal bests and parents: feasible, dearer
    best = int(np.flatnonzero(violation == 0)[np.argmin(costs[violation == 0])])
    X = rng.uniform(-1, 1, (n, d))
    fields: dict[str, Any] = {
        "X": X, "V": rng.uniform(-0.1, 0.1, (n, d)), "costs": costs, "violation": violation,
        "pbest_X": rng.uniform(-1, 1, (n, d)), "pbest_cost": side_cost.copy(), "pbest_violation": np.zeros(n),
        "parent_X": rng.uniform(-1, 1, (n, d)), "parent_cost": side_cost.copy(), "parent_violation": np.zeros(n),
        "best_x": X[best].copy(), "best_cost": float(costs[best]), "best_violation": 0.0,
        "iteration": 3, "evaluations": 4 * n,
    }
    constrained = SwarmState(**fields)
    top = max(float(fields[c][fields[v] <= 0].max()) for c, v in PAIRS) + 1.0
    substitute = dict(fields)
    for cost_field, violation_field in PAIRS:
        c, v = fields[cost_field], fields[violation_field]
        substitute[cost_field] = np.where(v > 0, top + v, c)
        del substitute[violation_field]
    del substitute["best_violation"]
    return constrained, SwarmState(**substitute)


def _context(rule: ComparisonRule, d: int) -> RunContext:
    per_individual = frozenset({"X", "costs", "violation", "V", "pbest_X", "pbest_cost", "pbest_violation",
                                "parent_X", "parent_cost", "parent_violation"})
    return RunContext(-np.ones(d), np.ones(d), np.random.default_rng(SEED), 10, per_individual, rule)


def _act(op: Operator, state: SwarmState, rule: ComparisonRule, companions: tuple[Operator, ...] = ()) -> dict[str, Any]:
    """``op.step`` on a copy of ``state`` after the ``setup`` of ``op`` and its companions (the other
    operators of its algorithm), and the ``step`` of a companion that provides a field ``op``
    requires (JADE's drawn ``F_i``, ``CR_i``), and of the companions those need in turn; these add
    only the fields the probe state lacks."""
    state = state.copy()
    ctx = _context(rule, state.X.shape[1])
    for other in (*companions, op):
        extra = other.setup(state, ctx)
        if extra:
            state.update({k: v for k, v in extra.items() if k not in state})
    needed = {f for f in op.requires if f not in state}
    for _ in range(2 * len(companions) + 1):  # a chain: CMA-ES's step size needs cma_mean's steps, which need the samples
        needed = {f for f in needed if f not in state}
        if not needed:
            break
        for other in companions:
            if set(other.provides) & needed:
                lacking = {f for f in other.requires if f not in state}
                if lacking:
                    needed |= lacking
                    continue
                state.update({k: v for k, v in other.step(state, ctx).items() if k in needed})
    return dict(op.step(state, ctx))


def _differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """The fields (other than costs and violations, which the probe states hold differently) in which
    two outputs differ."""
    skip = {c for pair in PAIRS for c in pair}
    differ = []
    for key in sorted(set(a) | set(b)):
        if key in skip:
            continue
        if key not in a or key not in b:
            differ.append(key)
            continue
        x, y = np.asarray(a[key]), np.asarray(b[key])
        try:
            same = x.shape == y.shape and np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
        except (TypeError, ValueError):
            same = False
        if not same:
            differ.append(key)
    return differ


def operators_of(subject: Operator | Optimizer | type[Operator]) -> list[Operator]:
    """The operators to probe: the operator itself (a class is built with its defaults), or every
    distinct operator of an algorithm's initialisation and schedule."""
    if isinstance(subject, type) and issubclass(subject, Operator):
        return [subject()]
    if isinstance(subject, Operator):
        return [subject]
    if isinstance(subject, Optimizer):
        seen: dict[int, Operator] = {}
        for op in (*subject.init.operators, *subject.schedule.operators):
            seen.setdefault(id(op), op)
        return list(seen.values())
    raise TypeError(f"check_ranks_through_rule takes an Operator (class or instance) or an Optimizer, "
                    f"not {type(subject).__name__}")


def check_ranks_through_rule(subject: Operator | Optimizer | type[Operator], d: int = 2) -> list[str]:
    """Check spec C9 on an operator or on every operator of an algorithm (see the module's text).

    Returns the names of the operators that declare ``compares_rows`` (all checked); raises
    :class:`AssertionError` naming the first operator that compares rows other than through the rule.
    """
    constrained, substitute = probe_states(d)
    comparing = []
    operators = operators_of(subject)
    for op in operators:
        name = op.name or type(op).__name__
        companions = tuple(other for other in operators if other is not op)
        try:
            by_rule = _act(op, constrained, FeasibilityRule(), companions)
            by_order = _act(op, substitute, ComparisonRule(), companions)
        except Exception as exc:  # noqa: BLE001 - a probe that cannot run is a failure to report
            raise AssertionError(f"operator '{name}': the C9 probe could not run on a population of "
                                 f"{N_ROWS} rows with violations: {type(exc).__name__}: {exc}") from exc
        differ = _differences(by_rule, by_order)
        if differ:
            declared = "" if op.compares_rows else " (and it does not declare compares_rows)"
            raise AssertionError(
                f"operator '{name}' does not compare rows through ctx.rule (C9){declared}: under the feasibility "
                f"rules it acts otherwise than on the same rows ranked in feasibility order by cost alone "
                f"(fields {', '.join(differ)} differ); it prefers a cheap infeasible row over a feasible one"
            )
        if op.compares_rows:
            by_cost = _act(op, constrained, ComparisonRule(), companions)
            if not _differences(by_rule, by_cost):
                raise AssertionError(
                    f"operator '{name}' declares compares_rows, but acts the same under the feasibility rules and "
                    f"under raw costs on a population whose cheapest rows are infeasible: no comparison was reached"
                )
            comparing.append(name)
    return comparing
