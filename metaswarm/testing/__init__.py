"""Conformance suite: the properties every operator, algorithm and problem plugin must have.

Third parties run the same functions on their plugins as the project runs on its own::

    from metaswarm.testing import check_operator, check_algorithm, check_problem

    def test_my_operator():
        check_operator(MyOperator)

Each ``check_*`` raises :class:`AssertionError` naming the property that failed.
See :mod:`metaswarm.testing.strategies` for hypothesis strategies of bounds, swarms and problems.
"""

from metaswarm.testing.conformance import (
    check_algorithm,
    check_operator,
    check_problem,
    example_state,
    ShiftedSphere,
)

__all__ = ["check_algorithm", "check_operator", "check_problem", "example_state", "ShiftedSphere"]
