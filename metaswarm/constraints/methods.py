"""The four built-in constraint-handling methods (spec C5–C8), each a rule behind C9."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from metaswarm.base.errors import ConfigError, UnknownNameError
from metaswarm.base.params import Params
from metaswarm.constraints.model import EQUALITY_TOLERANCE, Evaluation
from metaswarm.constraints.rule import ComparisonRule, ConstraintMethod


# ---------------------------------------------------------------------------------- penalty (C5)
class PenaltyParams(Params):
    factor: float | None = Field(
        None, ge=0, description="P of C5: added once to every infeasible row; None: the problem's own (UCAV: 5), else 1"
    )
    form: Literal["row", "constraint"] | None = Field(
        None, description="'row': f + P·[v > 0] + v (C5); 'constraint': f + Σ_j [t_j > 0]·(P + t_j), one P per "
        "violated constraint, t_j its C2 term (the UCAV paper's cost, C4); None: the problem's stated form, else 'row'"
    )


class PenaltyRule(ComparisonRule):
    """The row's cost holds the penalty (C5); rows compare by it alone.

    ``form = "row"``: ``f + P·[v > 0] + v``. ``form = "constraint"``: ``P + t_j`` is added onto ``f``
    for each violated constraint, left to right in the problem's order, ``t_j = max(0, g_j)`` or
    ``max(0, |h_k| − δ)`` (C2's term, unscaled): the paper's UCAV cost (Eq. 2 with U6, U11, U12;
    spec C4), computed in the same floating-point order as the terms of Eq. 2.
    """

    name = "penalty"

    def __init__(self, factor: float, form: str = "row"):
        self.factor = float(factor)
        self.form = form

    def fitness(self, objective, violation):
        return objective + self.factor * (violation > 0) + violation

    def fitness_of(self, evaluation, objective, violation):
        if self.form != "constraint" or evaluation is None:
            return self.fitness(objective, violation)
        return constraint_penalised(objective, evaluation, self.factor)


def constraint_penalised(objective: np.ndarray, evaluation: Evaluation, factor: float) -> np.ndarray:
    """``f + Σ_j [t_j > 0]·(P + t_j)`` of :class:`PenaltyRule`'s ``"constraint"`` form, the terms added
    one at a time in the order of the constraints (inequalities first), so that the sum is the
    same floating-point number as a cost that adds its penalty terms in that order."""
    total = np.array(objective, dtype=float, copy=True)
    columns = []
    if evaluation.ineq is not None:
        columns.extend(np.maximum(evaluation.ineq[:, j], 0.0) for j in range(evaluation.ineq.shape[1]))
    if evaluation.eq is not None:
        columns.extend(np.maximum(np.abs(evaluation.eq[:, k]) - EQUALITY_TOLERANCE, 0.0)
                       for k in range(evaluation.eq.shape[1]))
    for term in columns:
        violated = term > 0
        if violated.any():
            total += np.where(violated, factor + term, 0.0)
        unknown = np.isnan(term)
        if unknown.any():  # a row that cannot be judged ranks last, as its violation (C2) says
            total[unknown] = np.inf
    return total


class Penalty(ConstraintMethod):
    """Static penalty (C5): rank by ``f + P·[v > 0] + v``, the paper's form, with the problem's ``P``;
    or, with ``form = "constraint"`` (the form a problem may state as ``penalty_form``, as the UCAV
    problems do, C4), by ``f`` plus ``P + t_j`` for each violated constraint."""

    name = "penalty"
    description = "static penalty: rank by f + P·[v > 0] + v (C5), the paper's form"
    Params = PenaltyParams

    def make_rule(self, problem, rng):
        factor = self.params.factor
        if factor is None:
            factor = getattr(problem, "penalty_factor", None)
        form = self.params.form or getattr(problem, "penalty_form", None) or "row"
        if form not in ("row", "constraint"):
            raise ConfigError(f"problem '{getattr(problem, 'name', problem)}' states penalty_form = {form!r}: "
                              f"expected 'row' or 'constraint'")
        return PenaltyRule(1.0 if factor is None else factor, form)


# ---------------------------------------------------------------------------------- feasibility (C6)
class FeasibilityRule(ComparisonRule):
    """Deb's rules (C6): feasible beats infeasible; feasible rows by ``f``; infeasible rows by ``v``."""

    name = "feasibility"
    uses_violation = True

    def better(self, cost_a, violation_a, cost_b, violation_b):
        cost_a, cost_b = np.asarray(cost_a), np.asarray(cost_b)
        va, vb = np.asarray(violation_a), np.asarray(violation_b)
        both_feasible = (va <= 0) & (vb <= 0)
        return np.where(both_feasible, cost_a < cost_b, va < vb)

    def order(self, costs, violation, *, stable=True):
        return np.lexsort((costs, violation))

    def best(self, costs, violation):
        return int(self.order(costs, violation)[0])

    def compares_by_cost(self, costs, violation):
        return np.asarray(violation) <= 0


class Feasibility(ConstraintMethod):
    """Feasibility rules (Deb 2000, C6): pymoo's default for constrained problems."""

    name = "feasibility"
    description = "Deb's feasibility rules (C6): feasible first, then by cost; infeasible rows by violation"

    def make_rule(self, problem, rng):
        return FeasibilityRule()


# ---------------------------------------------------------------------------------- epsilon (C7)
class EpsilonParams(Params):
    theta: float = Field(0.2, gt=0, le=1, description="ε(0) is the violation of the θ·Np-th best row of the first population (C7)")
    cp: float = Field(5.0, gt=0, description="exponent of ε(t) = ε(0)·(1 − t/Tc)^cp (C7)")
    control_share: float = Field(0.2, gt=0, le=1, description="Tc as a share of the planned iterations T (C7)")


class EpsilonRule(ComparisonRule):
    """The ε-level comparison (Takahama & Sakai 2006, C7): rows with ``v ≤ ε(t)`` (or equal ``v``)
    compare by ``f``, others by ``v``; ``ε(t) = ε(0)·(1 − t/Tc)^cp`` for ``t < Tc``, then 0."""

    name = "epsilon"
    uses_violation = True

    def __init__(self, params: EpsilonParams):
        self.params = params
        self.epsilon0 = 0.0
        self.control = 1
        self.level = 0.0

    def start(self, violation, planned_iterations):
        ranked = np.sort(np.asarray(violation, dtype=float))
        theta = min(ranked.shape[0] - 1, int(self.params.theta * ranked.shape[0]))
        value = float(ranked[theta]) if ranked.size else 0.0
        self.epsilon0 = value if np.isfinite(value) else 0.0
        self.control = max(1, int(round(self.params.control_share * planned_iterations)))
        self.level = self.epsilon0

    def advance(self, iteration):
        t = iteration
        self.level = self.epsilon0 * (1 - t / self.control) ** self.params.cp if t < self.control else 0.0

    def _key(self, violation):
        violation = np.asarray(violation)
        return np.where(violation <= self.level, 0.0, violation)

    def better(self, cost_a, violation_a, cost_b, violation_b):
        ka, kb = self._key(violation_a), self._key(violation_b)
        return np.where(ka == kb, np.asarray(cost_a) < np.asarray(cost_b), ka < kb)

    def order(self, costs, violation, *, stable=True):
        return np.lexsort((costs, self._key(violation)))

    def best(self, costs, violation):
        return int(self.order(costs, violation)[0])

    def compares_by_cost(self, costs, violation):
        return np.asarray(violation) <= self.level

    def state(self) -> dict[str, Any]:
        return {"epsilon0": self.epsilon0, "control": self.control, "level": self.level}

    def restore(self, state):
        self.epsilon0, self.control, self.level = float(state["epsilon0"]), int(state["control"]), float(state["level"])


class Epsilon(ConstraintMethod):
    """The ε constrained method (Takahama & Sakai 2006, C7)."""

    name = "epsilon"
    description = "ε-constrained comparison (C7): by cost within a violation level ε(t) that shrinks to 0"
    Params = EpsilonParams

    def make_rule(self, problem, rng):
        return EpsilonRule(self.params)


# ---------------------------------------------------------------------------------- stochastic ranking (C8)
class StochasticRankingParams(Params):
    probability: float = Field(0.45, ge=0, le=1, description="P_f: chance to compare by cost when a row is infeasible (C8)")
    sweeps: int | None = Field(None, ge=1, description="N, the most sweeps of a ranking; None: the number of rows")


class StochasticRankingRule(ComparisonRule):
    """Stochastic ranking (Runarsson & Yao 2000, C8), as odd–even transposition sweeps: in each
    sweep every adjacent pair compares by ``f`` if both rows are feasible or with probability
    ``P_f``, else by ``v``; at most ``N`` sweeps, fewer once a sweep swaps nothing. The draws
    come from the run's generator."""

    name = "stochastic_ranking"
    uses_violation = True

    def __init__(self, params: StochasticRankingParams, rng: np.random.Generator):
        self.params = params
        self.rng = rng

    def _by_cost(self, va, vb, size):
        both_feasible = (va <= 0) & (vb <= 0)
        return both_feasible | (self.rng.random(size) < self.params.probability)

    def better(self, cost_a, violation_a, cost_b, violation_b):
        ca, cb = np.broadcast_arrays(np.asarray(cost_a, dtype=float), np.asarray(cost_b, dtype=float))
        va, vb = np.broadcast_arrays(np.asarray(violation_a, dtype=float), np.asarray(violation_b, dtype=float))
        by_cost = self._by_cost(va, vb, ca.shape)
        return np.where(by_cost, ca < cb, va < vb)

    def order(self, costs, violation, *, stable=True):
        """At most ``N`` sweeps (:func:`.ranking_kernel.sweep`), each with ``n − 1`` draws: the
        pairs at even positions, then those at odd ones, in order."""
        costs = np.ascontiguousarray(costs, dtype=float)
        violation = np.ascontiguousarray(violation, dtype=float)
        n = costs.shape[0]
        index = np.arange(n)
        if n < 2:
            return index
        sweep = _ranking_kernel().sweep
        probability = float(self.params.probability)
        for _ in range(self.params.sweeps or n):
            if not sweep(index, costs, violation, self.rng.random(n - 1), probability):
                break
        return index

    def best(self, costs, violation):
        # the best row by the feasibility rules: ranking noise must not lose the best-so-far
        return int(np.lexsort((costs, violation))[0])

    def worst(self, costs, violation):
        return int(np.lexsort((costs, violation))[-1])

    def compares_by_cost(self, costs, violation):
        return np.asarray(violation) <= 0


_kernels: list = []


def _ranking_kernel():
    """:mod:`.ranking_kernel`, imported on first use (numba loads only when a run ranks with
    stochastic ranking)."""
    if not _kernels:
        from metaswarm.constraints import ranking_kernel
        _kernels.append(ranking_kernel)
    return _kernels[0]


class StochasticRanking(ConstraintMethod):
    """Stochastic ranking (Runarsson & Yao 2000, C8)."""

    name = "stochastic_ranking"
    description = "stochastic ranking (C8): bubble-sort-like sweeps comparing by cost with probability P_f"
    Params = StochasticRankingParams

    def make_rule(self, problem, rng):
        return StochasticRankingRule(self.params, rng)


BUILTIN_METHODS: tuple[type[ConstraintMethod], ...] = (Penalty, Feasibility, Epsilon, StochasticRanking)


def method_named(name: str, methods=None, **params) -> ConstraintMethod:
    """The method registered as ``name`` (the built-ins unless ``methods`` maps names to classes)."""
    table = {m.name: m for m in BUILTIN_METHODS} if methods is None else dict(methods)
    if name not in table:
        raise UnknownNameError("constraint handling method", name, table)
    return table[name](**params)
