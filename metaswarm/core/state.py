"""The explicit swarm state that operators read, and the run context they are handed."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from metaswarm.constraints.rule import ComparisonRule

#: The fields every run's state has, kept up to date by the engine.
STANDARD_FIELDS = frozenset({"X", "costs", "best_x", "best_cost", "iteration", "evaluations"})


class SwarmState:
    """The state of one run: a namespace of arrays and counters.

    Fields every run has (kept up to date by the engine):

    ``X`` (n, d)
        Current positions.
    ``costs`` (n,)
        Costs of ``X`` as of the most recent evaluation step (``inf`` where a row was not
        evaluated, e.g. the tail of a batch cut by the FE budget, or where the cost was NaN/inf).
    ``best_x`` (d,), ``best_cost``
        Best-so-far position and cost over the whole run (elitist archive, spec A1: this is
        ``X_g`` of the PIO papers).
    ``iteration``
        Current iteration ``t`` (1-based inside the main loop, 0 during initialisation).
    ``evaluations``
        Function evaluations spent so far.

    Operators add their own fields (``V`` for velocities, ``pbest_X`` for PSO...). Operators
    never modify a state or its arrays: their ``step`` returns a mapping of new values, which
    the engine applies.
    """

    def __init__(self, **fields: Any):
        self.__dict__.update(fields)

    def update(self, fields) -> None:
        """Apply the new values an operator returned (engine use)."""
        self.__dict__.update(fields)

    def copy(self) -> "SwarmState":
        """A deep copy of every array field (for tests and snapshots)."""
        return SwarmState(**{k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()})

    def fields(self) -> dict[str, Any]:
        return dict(self.__dict__)

    def global_best(self) -> np.ndarray:
        """``X_g``: the best position so far (A1); while no cost was finite yet, the current
        population's lowest-cost row stands in."""
        return self.best_x if self.best_x is not None else self.X[self.costs.argmin()]

    def __contains__(self, name: str) -> bool:
        return name in self.__dict__

    def __repr__(self) -> str:
        shown = ", ".join(
            f"{k}={v.shape}" if isinstance(v, np.ndarray) else f"{k}={v!r}" for k, v in self.__dict__.items()
        )
        return f"SwarmState({shown})"


@dataclass
class RunContext:
    """What an operator may use besides the state: bounds, the random generator, the plan.

    ``rng`` is the run's one :class:`numpy.random.Generator`: every random draw comes from it.
    ``planned_iterations`` is ``Nc`` of the papers, the run's planned length (spec A17): the
    iteration budget; under an FE budget, that budget divided by the FEs one iteration spends;
    otherwise the optimizer's configured value.
    """

    lower: np.ndarray
    upper: np.ndarray
    rng: np.random.Generator
    planned_iterations: int = 200
    #: State fields with one row per individual; operators that resize the population
    #: (landmark halving) keep exactly these in step. The engine fills it from the
    #: ``per_individual`` declarations of the run's operators.
    per_individual: frozenset = frozenset({"X", "costs", "V", "violation"})
    #: The run's comparison rule (C9): every comparison or ranking of rows goes through it. For an
    #: unconstrained problem it compares costs alone.
    rule: ComparisonRule = field(default_factory=ComparisonRule)

    def __post_init__(self):
        self.span = self.upper - self.lower

    def progress(self, t: int) -> float:
        """``t / Nc`` for schedules such as Eqs. 21 and 25, capped at 1 for runs that go past
        their plan (under a target-cost or time termination)."""
        return min(1.0, t / self.planned_iterations)

    @property
    def dimension(self) -> int:
        return self.lower.shape[0]

    @classmethod
    def for_bounds(cls, lower, upper, seed=None, planned_iterations: int = 200) -> "RunContext":
        lower = np.asarray(lower, dtype=float)
        upper = np.asarray(upper, dtype=float)
        return cls(lower, upper, np.random.default_rng(seed), planned_iterations)
