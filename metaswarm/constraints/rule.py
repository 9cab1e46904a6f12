"""The one comparison rule of a run (spec C9), and the interface of constraint-handling methods.

Every place an algorithm compares or ranks rows asks the run's :class:`ComparisonRule`
(``ctx.rule``): the engine's best-so-far, personal and global bests, greedy selections, the
landmark sort, CMA-ES's and JADE's rankings, target terminations. A row is ``(cost, violation)``:
``cost`` is what the state's ``costs`` holds (the method's fitness, :meth:`ComparisonRule.fitness`)
and ``violation`` the C2 sum, 0 for a feasible row and for every row of an unconstrained problem.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from metaswarm.base.params import Configured


class ComparisonRule:
    """How one run compares rows; made per run by a :class:`ConstraintMethod`.

    The base class compares costs alone: it is the rule of every unconstrained problem, whatever
    the method, so that an unconstrained run is the same under every method.
    """

    #: The method's registry name (``"cost"``: the rule of an unconstrained run).
    name: ClassVar[str] = "cost"
    #: True if :meth:`better` and :meth:`order` look at the violation at all.
    uses_violation: ClassVar[bool] = False

    # ------------------------------------------------------------------ what operators call
    def fitness(self, objective: np.ndarray, violation: np.ndarray) -> np.ndarray:
        """The ``costs`` the state holds for rows of these objectives and violations (default: ``f``)."""
        return objective

    def fitness_of(self, evaluation: Any, objective: np.ndarray, violation: np.ndarray) -> np.ndarray:
        """:meth:`fitness` for a rule that needs the raw constraint values of the batch (the
        :class:`~metaswarm.constraints.Evaluation`), as ``penalty``'s per-constraint form does;
        ``objective`` is the evaluation's ``costs`` with non-finite values made ``inf``. The engine
        calls this one; by default it is :meth:`fitness`."""
        return self.fitness(objective, violation)

    def better(self, cost_a, violation_a, cost_b, violation_b) -> np.ndarray:
        """Elementwise: is row ``a`` strictly better than row ``b``?"""
        return np.asarray(cost_a) < np.asarray(cost_b)

    def at_least_as_good(self, cost_a, violation_a, cost_b, violation_b) -> np.ndarray:
        """Elementwise: is row ``a`` better than or as good as row ``b`` (a tie keeps ``a``)?"""
        return ~self.better(cost_b, violation_b, cost_a, violation_a)

    def order(self, costs: np.ndarray, violation: np.ndarray, *, stable: bool = True) -> np.ndarray:
        """Row indices, best first. ``stable=False`` allows numpy's default sort for a cost-only
        rule (ties may then come in any order, as with ``np.argsort``)."""
        return np.argsort(costs, kind="stable") if stable else np.argsort(costs)

    def best(self, costs: np.ndarray, violation: np.ndarray) -> int:
        """Index of the best row (the first of equals)."""
        return int(np.argmin(costs))

    def worst(self, costs: np.ndarray, violation: np.ndarray) -> int:
        """Index of the worst row: for a cost-only rule the first of the highest costs (``np.argmax``),
        else the last row of :meth:`order` (e.g. the predator's origin, Eq. 21)."""
        if not self.uses_violation:
            return int(np.argmax(costs))
        return int(self.order(costs, violation)[-1])

    def compares_by_cost(self, costs: np.ndarray, violation: np.ndarray) -> np.ndarray:
        """Elementwise: does the rule compare this row with others like it by cost alone? True for
        every row of a cost-only rule (and of ``penalty``, whose cost holds the penalty); the
        feasible rows under ``feasibility`` and ``stochastic_ranking``; the rows within the level
        ``ε(t)`` under ``epsilon``. PIO's landmark centre weighs these rows by their cost."""
        return np.ones(np.shape(costs), dtype=bool)

    # ------------------------------------------------------------------ what the engine calls
    def start(self, violation: np.ndarray, planned_iterations: int) -> None:
        """Called once with the violations of the first population (ε's level, C7)."""

    def advance(self, iteration: int) -> None:
        """Called before every iteration ``t`` (ε's schedule, C7)."""

    def feasible(self, violation) -> np.ndarray:
        return np.asarray(violation) <= 0

    def state(self) -> dict[str, Any]:
        """The rule's run state as plain data (kept in checkpoints)."""
        return {}

    def restore(self, state: dict[str, Any]) -> None:
        """Take the state :meth:`state` returned."""


CostRule = ComparisonRule


def row_violation(state: Any) -> np.ndarray | None:
    """The violations of the state's rows (``state.violation``) on a constrained run, ``None`` on
    an unconstrained one, whose rule compares costs alone and never looks at them (C9).

    Operators that keep rows aside (personal bests, parents) keep their violations beside their
    costs only when this is not ``None``, so an unconstrained run's state is what it always was.
    """
    return getattr(state, "violation", None)


class ConstraintMethod(Configured):
    """A constraint-handling method: its hyperparameters, and the rule it makes for one run.

    Subclasses set ``name``, ``description`` and ``Params`` (a pydantic model, as operators do)
    and implement :meth:`make_rule` for constrained problems. Register one through the
    ``metaswarm_constraint_methods`` hook.
    """

    configured_as: ClassVar[str] = "constraint handling"

    def rule(self, problem: Any, rng: np.random.Generator) -> ComparisonRule:
        """The rule of one run on ``problem``: :class:`ComparisonRule` for an unconstrained problem,
        else :meth:`make_rule`."""
        if not (getattr(problem, "n_ieq", 0) or getattr(problem, "n_eq", 0)):
            return ComparisonRule()
        return self.make_rule(problem, rng)

    def make_rule(self, problem: Any, rng: np.random.Generator) -> ComparisonRule:
        raise NotImplementedError
