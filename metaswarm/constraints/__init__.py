"""Constraints (spec C1–C9): what a constrained evaluation is, and the methods that compare rows.

A problem that declares constraints returns an :class:`Evaluation` (costs ``f`` with the raw
inequality values ``G`` and equality values ``H``) from one batch call (C1); :func:`violation`
sums them into one number per row (C2). A :class:`ConstraintMethod` (``penalty``,
``feasibility``, ``epsilon``, ``stochastic_ranking``, or a plugin's) makes, for one run, the
:class:`ComparisonRule` through which every operator compares and ranks rows (C9).

This package imports only :mod:`metaswarm.base`; the engine (:mod:`metaswarm.core`) builds on it.
"""

from metaswarm.constraints.methods import (
    BUILTIN_METHODS, Epsilon, Feasibility, Penalty, StochasticRanking, method_named,
)
from metaswarm.constraints.model import Evaluation, as_evaluation, violation
from metaswarm.constraints.rule import CostRule, ComparisonRule, ConstraintMethod, row_violation

__all__ = [
    "BUILTIN_METHODS", "ComparisonRule", "ConstraintMethod", "CostRule", "Epsilon", "Evaluation", "Feasibility",
    "Penalty", "StochasticRanking", "as_evaluation", "method_named", "row_violation", "violation",
]
