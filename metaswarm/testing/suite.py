"""Running the named checks: :func:`parametrize_with_checks` for pytest, :func:`check_all` and the
``check_operator`` / ``check_algorithm`` / ``check_problem`` wrappers.

An object to check is a registry name (``"pso"``, ``"clip"``, ``"sphere"``; ``"operator:NAME"``
where a name is in two tables), an operator class, an :class:`~metaswarm.registry.entries.AlgorithmEntry`,
a factory of optimizers, an optimizer, a :class:`~metaswarm.registry.entries.ProblemEntry` (each of its
``examples``) or a problem. Its tags (:mod:`metaswarm.testing._checks`) choose the checks.
"""

from __future__ import annotations

import functools
import inspect
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from metaswarm.registry.entries import AlgorithmEntry, ProblemEntry
from metaswarm.core.operator import Operator
from metaswarm.core.optimizer import Optimizer
from metaswarm.core.problem import Problem
from metaswarm.testing import algorithm_checks, operator_checks, problem_checks  # noqa: F401  (they register their checks)
from metaswarm.testing._checks import CHECKS, Check, algorithm_tags, checks_for, operator_tags, problem_tags

KIND_TABLES = {"operator": "operators", "algorithm": "algorithms", "problem": "problems"}


@dataclass
class Subject:
    """One object to check: its kind, the name failures and test ids use, the object the checks
    take, the settings they are given, its tags, and what ``expected_failed_checks`` may key it by."""

    kind: str
    name: str
    obj: Any
    tags: frozenset[str]
    settings: dict[str, Any] = field(default_factory=dict)
    keys: tuple[Any, ...] = ()

    def checks(self) -> list[Check]:
        return checks_for(self.kind, self.tags)

    def bound(self, check: Check) -> Callable[[Any], None]:
        """``check`` with this subject's name and the settings it takes: call it with :attr:`obj`."""
        accepted = inspect.signature(check.function).parameters
        settings = {k: v for k, v in self.settings.items() if k in accepted}
        bound = functools.partial(check.function, self.name, **settings)
        functools.update_wrapper(bound, check.function)
        return bound


def _registry():
    from metaswarm.registry import get_registry

    return get_registry()


def _operator_subject(cls: type[Operator], params=None, providers=None, keys=()) -> Subject:
    if providers is None:
        providers = [r.obj for r in _registry().operators.values()]
    name = cls.name or cls.__name__
    return Subject("operator", name, cls, operator_tags(cls), {"params": dict(params or {}), "providers": tuple(providers)},
                   (name, cls, *keys))


def _algorithm_subject(algorithm, params=None, name=None, keys=(), **settings) -> Subject:
    model = algorithm_checks.algorithm_model(algorithm)
    optimizer = algorithm_checks.algorithm_factory(algorithm, params)()
    if name is None:
        name = getattr(algorithm, "name", None) if isinstance(algorithm, (AlgorithmEntry, Optimizer)) else None
        name = name or getattr(algorithm, "__name__", None) or type(algorithm).__name__
    return Subject("algorithm", name, algorithm, algorithm_tags(model, optimizer), {"params": params, **settings},
                   (name, algorithm, *keys))


def _problem_subject(problem: Problem, name=None, keys=(), **settings) -> Subject:
    if name is None:  # a problem that kept the base class's name is called by its class
        own = getattr(problem, "name", "")
        name = own if own and own != Problem.name else type(problem).__name__
    return Subject("problem", name, problem, problem_tags(problem), settings, (name, problem, *keys))


def _example_name(entry_name: str, values: Mapping[str, Any]) -> str:
    """``ucav(waypoints=3,scenario=case2.toml)``: a path shows its file name only, so ids do not
    depend on where the package is installed."""

    def shown(v):
        return Path(v).name if isinstance(v, os.PathLike) or (isinstance(v, str) and os.sep in v) else v

    return entry_name if not values else f"{entry_name}({','.join(f'{k}={shown(v)}' for k, v in values.items())})"


def subjects(obj: Any) -> list[Subject]:
    """What ``obj`` stands for: one subject, or one per example of a problem entry."""
    if isinstance(obj, str):
        return _named(obj)
    if isinstance(obj, type) and issubclass(obj, Operator):
        return [_operator_subject(obj)]
    if isinstance(obj, Operator):
        return [_operator_subject(type(obj), obj.params.model_dump(), keys=(obj,))]
    if isinstance(obj, AlgorithmEntry):
        return [_algorithm_subject(obj)]
    if isinstance(obj, ProblemEntry):
        return [_problem_subject(obj.create(**values), _example_name(obj.name, values), keys=(obj, obj.name))
                for values in obj.examples]
    if isinstance(obj, Problem):
        return [_problem_subject(obj)]
    if isinstance(obj, type) and issubclass(obj, Problem):
        try:
            problem = obj()
        except TypeError as exc:
            raise ValueError(f"problem class {obj.__name__} needs arguments ({exc}): pass a built problem") from None
        return [_problem_subject(problem, keys=(obj,))]
    if isinstance(obj, Optimizer) or callable(obj):
        return [_algorithm_subject(obj)]
    raise TypeError(
        f"cannot check {obj!r}: pass a registry name, an operator class, an AlgorithmEntry, a factory of "
        f"optimizers, an optimizer, a ProblemEntry or a problem"
    )


def _named(text: str) -> list[Subject]:
    registry = _registry()
    kind, _, name = text.partition(":") if ":" in text else ("", "", text)
    kinds = [kind] if kind else [k for k, table in KIND_TABLES.items() if name in getattr(registry, table)]
    if kind and kind not in KIND_TABLES:
        raise ValueError(f"'{text}': the kind before ':' is one of {', '.join(KIND_TABLES)}")
    if not kinds or name not in getattr(registry, KIND_TABLES[kinds[0]]):
        raise ValueError(f"'{text}' is not a registered {kind or 'operator, algorithm or problem'}")
    if len(kinds) > 1:
        raise ValueError(f"'{name}' names a registered {' and a '.join(kinds)}: write {' or '.join(f'{k}:{name}' for k in kinds)}")
    kind = kinds[0]
    if kind == "operator":
        return [_operator_subject(registry.operator_class(name), keys=(text,))]
    if kind == "algorithm":
        return [_algorithm_subject(registry.algorithm(name), keys=(text,))]
    entry = registry.problem(name)
    return [_problem_subject(entry.create(**values), _example_name(name, values), keys=(text, entry, name))
            for values in entry.examples]


def _expected(subject: Subject, expected_failed_checks) -> dict[str, str]:
    found: dict[str, str] = {}
    for key, failures in (expected_failed_checks or {}).items():
        if any(key is k or (isinstance(key, str) and isinstance(k, str) and key == k) for k in subject.keys):
            found.update(failures)
    return found


def _check_expected(all_subjects: list[Subject], expected_failed_checks) -> None:
    """Refuse a key that matches no object and a check name that does not apply to it (a typo would
    otherwise silently expect nothing)."""
    for key, failures in (expected_failed_checks or {}).items():
        matched = [s for s in all_subjects if any(key is k or (isinstance(key, str) and key == k) for k in s.keys)]
        if not matched:
            raise ValueError(f"expected_failed_checks names {key!r}, which is none of the objects checked")
        applicable = {c.name for s in matched for c in s.checks()}
        unknown = sorted(set(failures) - applicable)
        if unknown:
            raise ValueError(
                f"expected_failed_checks[{key!r}] names {unknown}, which are not checks of that object "
                f"(its checks: {', '.join(sorted(applicable))})"
            )
        for check_name, reason in failures.items():
            if not isinstance(reason, str) or not reason.strip():
                raise ValueError(f"expected_failed_checks[{key!r}][{check_name!r}] needs a reason (a sentence)")


def parametrize_with_checks(objects: Iterable[Any], expected_failed_checks: Mapping[Any, Mapping[str, str]] | None = None):
    """A ``pytest.mark.parametrize`` of ``(obj, check)``: one test per object and applicable check.

    ::

        @parametrize_with_checks(["pso", MyOperator, MyProblem(3)],
                                 expected_failed_checks={"MyProblem": {"check_batch_order": "why"}})
        def test_conformance(obj, check):
            check(obj)

    Test ids read ``pso-check_fe_budget_exact``. ``expected_failed_checks`` maps an object's name
    (or the object itself) to ``{check_name: reason}``: those tests are marked
    ``xfail(strict=True)``, so they fail again once the check passes.
    """
    import pytest

    all_subjects = [s for obj in objects for s in subjects(obj)]
    _check_expected(all_subjects, expected_failed_checks)
    params = []
    for subject in all_subjects:
        expected = _expected(subject, expected_failed_checks)
        for check in subject.checks():
            marks = [pytest.mark.xfail(strict=True, reason=expected[check.name])] if check.name in expected else []
            params.append(pytest.param(subject.obj, subject.bound(check), id=f"{subject.name}-{check.name}", marks=marks))
    return pytest.mark.parametrize("obj, check", params)


def _run_checks(subject: Subject, skip: Iterable[str] = ()) -> None:
    skip = set(skip)
    for check in subject.checks():
        if check.name not in skip:
            subject.bound(check)(subject.obj)


def check_all(obj: Any, expected_failed_checks: Mapping[str, str] | None = None) -> None:
    """Run every applicable check on ``obj`` (every object it stands for), raising the first failure.

    The message starts with the failing check's name. ``expected_failed_checks``
    (``{check_name: reason}``) are skipped.
    """
    for subject in subjects(obj):
        _run_checks(subject, skip=(expected_failed_checks or {}))


def check_operator(operator_cls: type[Operator], params: dict[str, Any] | None = None,
                   providers: Iterable[type[Operator]] | None = None) -> None:
    """Every operator check on ``operator_cls`` built with ``params``; the first failure is raised.

    ``providers``: operator classes that can make the state fields it ``requires`` (default:
    every registered operator).
    """
    _run_checks(_operator_subject(operator_cls, params, None if providers is None else tuple(providers)))


def check_algorithm(entry: AlgorithmEntry | Callable[[], Optimizer], params: dict[str, Any] | None = None, *,
                    budgets: Iterable[int] = (157, 1000), convergence_evaluations: int = 10_000) -> None:
    """Every algorithm check on ``entry`` (built with ``params``) or on a factory of optimizers;
    the first failure is raised."""
    _run_checks(_algorithm_subject(entry, params, budgets=tuple(budgets), convergence_evaluations=convergence_evaluations))


def check_problem(problem: Problem, n: int = 16, seed: int = 0, batch: int = 301) -> None:
    """Every problem check on ``problem``; the first failure is raised."""
    _run_checks(_problem_subject(problem, n=n, seed=seed, batch=batch))


def all_checks() -> dict[str, list[Check]]:
    """Every registered check, by kind, in order."""
    return {kind: list(checks) for kind, checks in CHECKS.items()}
