"""The run ledger: what the engine books after every evaluation (spec A1, C3).

Function evaluations spent, NaN/inf costs counted, the elitist best-so-far (by the run's
comparison rule, C9), the iteration of its last improvement, the convergence history and, for a
constrained problem, the first evaluation that found a feasible row and the best feasible row.
A checkpoint holds :meth:`RunLedger.fields`; :meth:`RunLedger.from_fields` restores it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from metaswarm.constraints.rule import ComparisonRule
from metaswarm.core.state import SwarmState

INF = math.inf


@dataclass
class RunLedger:
    """Bookkeeping of one run; the engine alone writes it."""

    invalid: int = 0
    last_improvement: int = 0
    history_iterations: list[int] = field(default_factory=list)
    history_evaluations: list[int] = field(default_factory=list)
    history_best: list[float] = field(default_factory=list)
    #: constrained problems only (C3)
    first_feasible_evaluation: int | None = None
    best_objective: float = math.inf
    best_feasible_x: np.ndarray | None = None
    best_feasible_cost: float = math.inf

    def account(self, state: SwarmState, X: np.ndarray, k: int, costs: np.ndarray) -> None:
        """Book the costs of the first ``k`` rows of ``X`` (an unconstrained problem's)."""
        i = costs.argmin()
        c = costs.item(i)  # a Python float: the comparisons below cost less than on a numpy scalar
        if not (-INF < c and costs.item(costs.argmax()) < INF):  # a NaN fails both comparisons
            bad = ~np.isfinite(costs)
            self.invalid += int(bad.sum())
            costs = np.where(bad, math.inf, costs)
            i = costs.argmin()
            c = costs.item(i)
        n = X.shape[0]
        if k < n:  # rows past the FE budget were not evaluated
            full = np.full(n, math.inf)
            full[:k] = costs
            costs = full
        state.costs = costs
        state.evaluations += k
        if c < state.best_cost:
            state.best_cost = float(c)
            state.best_x = X[i].copy()
            self.last_improvement = state.iteration

    def account_constrained(self, state: SwarmState, X: np.ndarray, k: int, objective: np.ndarray,
                            violation: np.ndarray, rule: ComparisonRule, evaluation: Any = None) -> None:
        """Book a constrained batch: objective ``f`` and violation ``v`` of the first ``k`` rows (C3);
        ``evaluation`` (their :class:`~metaswarm.constraints.Evaluation`) goes to the rule's
        :meth:`~metaswarm.constraints.ComparisonRule.fitness_of`."""
        bad = ~np.isfinite(objective)
        if bad.any():
            self.invalid += int(bad.sum())
            objective = np.where(bad, math.inf, objective)
        feasible = violation <= 0
        if feasible.any():
            if self.first_feasible_evaluation is None:
                self.first_feasible_evaluation = state.evaluations + int(np.flatnonzero(feasible)[0]) + 1
            j = int(np.flatnonzero(feasible)[np.argmin(objective[feasible])])
            if objective[j] < self.best_feasible_cost:
                self.best_feasible_cost = float(objective[j])
                self.best_feasible_x = X[j].copy()
        costs = rule.fitness_of(evaluation, objective, violation)
        n = X.shape[0]
        if k < n:
            costs = np.concatenate([costs, np.full(n - k, math.inf)])
            violation = np.concatenate([violation, np.full(n - k, math.inf)])
            objective = np.concatenate([objective, np.full(n - k, math.inf)])
        state.costs = costs
        state.violation = violation
        state.evaluations += k
        i = rule.best(costs[:k], violation[:k])
        if state.best_x is None or rule.better(costs[i], violation[i], state.best_cost, state.best_violation):
            state.best_cost = float(costs[i])
            state.best_violation = float(violation[i])
            state.best_x = X[i].copy()
            self.best_objective = float(objective[i])
            self.last_improvement = state.iteration

    def record(self, state: SwarmState) -> None:
        """One point of the convergence history: after iteration ``state.iteration``."""
        self.history_iterations.append(state.iteration)
        self.history_evaluations.append(state.evaluations)
        self.history_best.append(state.best_cost)

    def fields(self) -> dict[str, Any]:
        """The ledger as plain values (arrays copied), for a checkpoint."""
        return {
            "invalid": self.invalid, "last_improvement": self.last_improvement,
            "history_iterations": list(self.history_iterations),
            "history_evaluations": list(self.history_evaluations), "history_best": list(self.history_best),
            "first_feasible_evaluation": self.first_feasible_evaluation, "best_objective": self.best_objective,
            "best_feasible_x": None if self.best_feasible_x is None else self.best_feasible_x.copy(),
            "best_feasible_cost": self.best_feasible_cost,
        }

    @classmethod
    def from_fields(cls, fields: dict[str, Any]) -> "RunLedger":
        known = {k: v for k, v in fields.items() if k in cls.__dataclass_fields__}
        ledger = cls(**known)
        ledger.history_iterations = list(ledger.history_iterations)
        ledger.history_evaluations = list(ledger.history_evaluations)
        ledger.history_best = list(ledger.history_best)
        return ledger
