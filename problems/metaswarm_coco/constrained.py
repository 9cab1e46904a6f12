"""COCO's ``bbob-constrained`` suite as metaswarm problems (spec C1, "Benchmarks").

The suite (Dufossé et al. 2022, "Benchmarking in the COCO platform: bbob-constrained") has 54
functions: nine bbob objectives, each with six numbers of linear inequality constraints (1, 3,
9, 9 + ⌊3d/4⌋, 9 + ⌊3d/2⌋, 9 + ⌊9d/2⌋), ``function = 6·(objective − 1) + k``. A
:class:`BbobConstrainedProblem` declares ``n_ieq = number_of_constraints`` and its ``evaluate``
returns a :class:`~metaswarm.constraints.Evaluation`: every row goes to ``cocoex``, its
constraints (``problem.constraint(x)``, met when ``≤ 0``) then its objective (``problem(x)``),
so that an attached observer sees every evaluation of both kinds in COCO's order. The box is
``[-5, 5]^d``; ``optimum_cost`` is the constrained optimum ``f_opt``, ``optimum_x`` its ``x_opt``
(feasible by construction), both read from ``cocoex``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm.base.params import Params
from metaswarm import ConfigError, Problem
from metaswarm.constraints import Evaluation

from .bbob import best_parameter

SUITE_NAME = "bbob-constrained"

#: The nine objectives of bbob-constrained, in the suite's order (``objective_of``).
OBJECTIVES = ("sphere", "ellipsoid separable", "linear slope", "ellipsoid", "discus", "bent cigar",
              "sum of different powers", "Rastrigin separable", "Rastrigin")

#: How many functions share one objective (the six constraint counts).
CONSTRAINT_VARIANTS = 6

FUNCTIONS = tuple(range(1, len(OBJECTIVES) * CONSTRAINT_VARIANTS + 1))


def objective_of(function: int) -> str:
    """The objective of a bbob-constrained function index (1–54)."""
    if function not in FUNCTIONS:
        raise ConfigError(f"bbob-constrained function {function!r} does not exist: it has functions 1-54")
    return OBJECTIVES[(function - 1) // CONSTRAINT_VARIANTS]


class BbobConstrainedParams(Params):
    """Parameters of the ``bbob-constrained`` problem."""

    function: int = Field(1, ge=1, le=54, description="bbob-constrained function index, 1-54")
    instance: int = Field(1, ge=1, le=10_000, description="instance (a random rotation, shift, f_opt and constraints)")
    dim: Literal[2, 3, 5, 10, 20, 40] = Field(10, description="dimension d (the dimensions cocoex provides)")


def coco_constrained_problem(function: int, instance: int, dim: int):
    """A fresh, unobserved ``cocoex`` bbob-constrained problem and its suite (which must outlive it)."""
    try:
        import cocoex
    except ImportError:
        raise ConfigError("problem 'bbob-constrained' needs COCO's cocoex: pip install 'metaswarm[coco]'") from None
    cocoex.log_level("warning")
    suite = cocoex.Suite(SUITE_NAME, "", f"dimensions:{dim} function_indices:{function} instance_indices:{instance}")
    return suite, suite.get_problem(0)


def constrained_optimum(function: int, instance: int, dim: int) -> tuple[np.ndarray, float]:
    """``(x_opt, f_opt)`` of an instance, from ``cocoex`` (on a separate, unobserved problem)."""
    return best_parameter(*coco_constrained_problem(function, instance, dim))


class BbobConstrainedProblem(Problem):
    """bbob-constrained function ``f`` instance ``i`` in dimension ``d``
    (``bbob-constrained_fFFF_iII_dDD``), with ``n_ieq`` linear inequality constraints.

    ``evaluate`` sends every row to the ``cocoex`` problem in :attr:`coco` (constraints, then
    objective), so an observer attached to it (:meth:`observe`) logs every evaluation and
    ``coco.evaluations`` / ``coco.evaluations_constraints`` count them. Pickled, the problem is
    rebuilt from its parameters (without an observer).
    """

    def __init__(self, params: BbobConstrainedParams):
        self._init(params)

    def _init(self, params: BbobConstrainedParams) -> None:
        f, i, d = params.function, params.instance, params.dim
        x_opt, f_opt = constrained_optimum(f, i, d)
        self._suite, self.coco = coco_constrained_problem(f, i, d)
        super().__init__(
            np.full(d, -5.0), np.full(d, 5.0), name=SUITE_NAME,
            description=f"bbob-constrained f{f} ({objective_of(f)}, {self.coco.number_of_constraints} "
                        f"constraints) instance {i}, d = {d}",
            optimum_cost=f_opt, optimum_x=x_opt,
        )
        self.n_ieq = int(self.coco.number_of_constraints)
        self.bbob_params = params
        self.params = params.model_dump()
        self.group = objective_of(f)

    @property
    def coco_id(self) -> str:
        """COCO's id, e.g. ``bbob-constrained_f008_i03_d05``."""
        return self.coco.id

    def observe(self, observer) -> None:
        """Attach a ``cocoex.Observer`` (``"bbob-constrained"``): it logs every later evaluation."""
        self.coco.observe_with(observer)

    def free(self) -> None:
        """Close the ``cocoex`` problem, which makes an attached observer write its last lines."""
        self.coco.free()

    def evaluate(self, X: np.ndarray) -> Evaluation:
        problem = self.coco
        X = np.asarray(X, dtype=float)
        ineq = np.empty((len(X), self.n_ieq))
        costs = np.empty(len(X))
        for k, x in enumerate(X):
            ineq[k] = problem.constraint(x)
            costs[k] = problem(x)
        return Evaluation(costs, ineq)

    def __getstate__(self):
        return {"bbob_params": self.bbob_params}

    def __setstate__(self, state):
        self._init(state["bbob_params"])
