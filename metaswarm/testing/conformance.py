"""The conformance suite behind :mod:`metaswarm.testing` (see DESIGN: properties every plugin must pass).

The checks themselves live in :mod:`~metaswarm.testing.operator_checks`,
:mod:`~metaswarm.testing.algorithm_checks` and :mod:`~metaswarm.testing.problem_checks`, one
named function per property; :mod:`~metaswarm.testing.suite` runs them. This module keeps the
names the suite has always offered.
"""

from metaswarm.testing._support import (  # noqa: F401
    EXAMPLE_BOUNDS,
    BoxSphere,
    Infeasible,
    ShiftedSphere,
    _drive_by_hand,
    _outside,
    _same,
    _sample_and_polish,
    _violating_values,
    _wild,
    example_state,
)
from metaswarm.testing.suite import check_algorithm, check_all, check_operator, check_problem, parametrize_with_checks  # noqa: F401
