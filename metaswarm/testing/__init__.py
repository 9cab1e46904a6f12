"""Conformance suite: the properties every operator, algorithm and problem plugin must have.

One named check per property (``check_fe_budget_exact``, ``check_survives_no_finite_cost``,
...), chosen for each object by tags derived from what it declares. Third parties run the same
checks on their plugins as the project runs on its own, one pytest test per object and check::

    from metaswarm.testing import parametrize_with_checks

    @parametrize_with_checks([MyOperator, "my_algorithm", MyProblem(3)])
    def test_conformance(obj, check):
        check(obj)

or all at once, raising the first failure: ``check_all(obj)``, ``check_operator(MyOperator)``,
``check_algorithm(entry)``, ``check_problem(problem)``. A failure is an :class:`AssertionError`
whose message starts with the check's name and names the object and what was seen.
See :mod:`metaswarm.testing.strategies` for hypothesis strategies of bounds, swarms and problems.
"""

from metaswarm.testing._checks import CHECKS, Check, algorithm_tags, operator_tags, problem_tags
from metaswarm.testing._support import BoxSphere, ShiftedSphere, example_state
from metaswarm.testing.suite import all_checks, check_algorithm, check_all, check_operator, check_problem, parametrize_with_checks, subjects

__all__ = [
    "CHECKS", "Check", "all_checks", "algorithm_tags", "operator_tags", "problem_tags",
    "check_algorithm", "check_all", "check_operator", "check_problem", "parametrize_with_checks", "subjects",
    "example_state", "BoxSphere", "ShiftedSphere",
]
