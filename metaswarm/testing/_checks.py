"""The table of named conformance checks and the tags that choose them.

Every check is a function ``check_<property>(name, obj, **settings)`` that raises
:class:`AssertionError` whose message starts with the check's name, then names the object and
what was seen. A check declares the kind of object it applies to and the tags it ``needs``
(all of them) or is skipped ``unless`` absent (none of them); the tags of an object come from
what its class already declares (:func:`operator_tags`, :func:`algorithm_tags`,
:func:`problem_tags`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

KINDS = ("operator", "algorithm", "problem")


@dataclass(frozen=True)
class Check:
    """One named property: ``function(name, obj, **settings)`` raises ``AssertionError`` if it fails."""

    name: str
    kind: str
    function: Callable[..., None]
    needs: frozenset[str] = frozenset()
    unless: frozenset[str] = frozenset()

    def applies(self, tags: frozenset[str]) -> bool:
        return self.needs <= tags and not (self.unless & tags)

    @property
    def summary(self) -> str:
        """The first line of the check's docstring."""
        return (self.function.__doc__ or "").strip().splitlines()[0] if self.function.__doc__ else ""


#: Every check, by kind, in the order :func:`metaswarm.testing.check_all` runs them.
CHECKS: dict[str, list[Check]] = {kind: [] for kind in KINDS}


def conformance_check(kind: str, *, needs: tuple[str, ...] = (), unless: tuple[str, ...] = ()):
    """Register the decorated ``check_<property>`` for objects of ``kind``.

    An ``AssertionError`` it raises is raised again with the check's name in front, so a
    failure reads ``check_fe_budget_exact: algorithm 'pso': used 160 FEs of a budget of 157``.
    """
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}: choose one of {', '.join(KINDS)}")

    def register(function: Callable[..., None]) -> Callable[..., None]:
        check_name = function.__name__

        @functools.wraps(function)
        def named(name: str, obj: Any, **settings: Any) -> None:
            try:
                function(name, obj, **settings)
            except AssertionError as exc:
                message = str(exc)
                if message.startswith(f"{check_name}: "):
                    raise
                raise AssertionError(f"{check_name}: {message}") from exc

        CHECKS[kind].append(Check(check_name, kind, named, frozenset(needs), frozenset(unless)))
        return named

    return register


def checks_for(kind: str, tags: frozenset[str]) -> list[Check]:
    """The checks that apply to an object of ``kind`` with ``tags``, in their order."""
    return [c for c in CHECKS[kind] if c.applies(tags)]


def operator_tags(operator_cls) -> frozenset[str]:
    """Tags of an operator class, from its declarations.

    ``deterministic`` or ``stochastic``; ``resizes_population``; ``keeps_in_bounds``;
    ``has_params`` (its ``Params`` has fields); ``reads_state_fields`` (``requires`` is not empty).
    """
    tags = {"deterministic" if operator_cls.deterministic else "stochastic"}
    if operator_cls.resizes_population:
        tags.add("resizes_population")
    if operator_cls.keeps_in_bounds:
        tags.add("keeps_in_bounds")
    if operator_cls.Params.model_fields:
        tags.add("has_params")
    if operator_cls.requires:
        tags.add("reads_state_fields")
    return frozenset(tags)


def algorithm_tags(model, optimizer) -> frozenset[str]:
    """Tags of an algorithm, from its parameter model (``None`` for a bare factory) and one
    optimizer it builds.

    ``may_leave_box`` (the optimizer declares it); ``has_params`` (a parameter model with
    fields); ``reading_sets`` (the model declares named reading sets, spec A19a–A19i);
    ``population_size`` (the model has that field).
    """
    tags = set()
    if getattr(optimizer, "may_leave_box", False):
        tags.add("may_leave_box")
    if model is not None and model.model_fields:
        tags.add("has_params")
        if isinstance(getattr(model, "reading_sets", None), dict) and "readings" in model.model_fields:
            tags.add("reading_sets")
        if "population_size" in model.model_fields:
            tags.add("population_size")
    return frozenset(tags)


def problem_tags(problem) -> frozenset[str]:
    """Tags of a problem: ``known_optimum`` if it states both ``optimum_x`` and ``optimum_cost``."""
    tags = set()
    if getattr(problem, "optimum_x", None) is not None and getattr(problem, "optimum_cost", None) is not None:
        tags.add("known_optimum")
    return frozenset(tags)
