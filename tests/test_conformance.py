"""The conformance suite over every registered plugin: built-ins and anything else installed."""

import pytest

from metaswarm.registry import get_registry
from metaswarm.testing import check_algorithm, check_operator, check_problem

REGISTRY = get_registry()
PROVIDERS = [r.obj for r in REGISTRY.operators.values()]


@pytest.mark.parametrize("name", sorted(REGISTRY.operators))
def test_operator_conformance(name):
    check_operator(REGISTRY.operator_class(name), providers=PROVIDERS)


@pytest.mark.parametrize("name", sorted(REGISTRY.algorithms))
def test_algorithm_conformance(name):
    check_algorithm(REGISTRY.algorithm(name))


@pytest.mark.parametrize(
    "name, params",
    [(name, params) for name in sorted(REGISTRY.problems) for params in REGISTRY.problem(name).examples],
)
def test_problem_conformance(name, params):
    check_problem(REGISTRY.make_problem(name, **params))


def test_every_registered_name_has_a_description():
    for table in (REGISTRY.operators, REGISTRY.algorithms, REGISTRY.problems):
        for entry in table.values():
            assert entry.description, f"{entry.name} has no description"
