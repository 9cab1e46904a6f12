"""The conformance suite over every registered plugin: built-ins and anything else installed.

One test per plugin and named check (``pso-check_fe_budget_exact``), so a failure names one
property of one plugin. Checks a built-in is known to fail are listed with the reason, and
fail this suite again once they pass (strict xfail).
"""

from metaswarm.registry import get_registry
from metaswarm.testing import parametrize_with_checks

REGISTRY = get_registry()
PLUGINS = (
    [REGISTRY.operator_class(name) for name in sorted(REGISTRY.operators)]
    + [REGISTRY.algorithm(name) for name in sorted(REGISTRY.algorithms)]
    + [REGISTRY.problem(name) for name in sorted(REGISTRY.problems)]
)

EXPECTED_FAILED_CHECKS = {}


@parametrize_with_checks(PLUGINS, expected_failed_checks=EXPECTED_FAILED_CHECKS)
def test_conformance(obj, check):
    check(obj)


def test_every_registered_name_has_a_description():
    for table in (REGISTRY.operators, REGISTRY.algorithms, REGISTRY.problems):
        for entry in table.values():
            assert entry.description, f"{entry.name} has no description"
