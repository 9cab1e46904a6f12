"""Termination criteria. Combine them with ``|``: the run stops at the first one met.

>>> from metaswarm.core.termination import MaxIterations, MaxEvaluations
>>> t = MaxIterations(200) | MaxEvaluations(90_000)
>>> [c.reason for c in t.criteria]
['max_iterations', 'max_evaluations']
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from metaswarm.base.errors import ConfigError


@dataclass(frozen=True)
class Progress:
    """What termination criteria look at, after every iteration."""

    iteration: int
    evaluations: int
    best_cost: float
    started: float  # time.perf_counter() at the start of the run
    last_improvement: int  # iteration of the last improvement of the best-so-far


class Termination:
    """Base class. ``reason`` names the criterion in ``Result.stop_reason``."""

    reason: str = "stopped"

    @property
    def criteria(self) -> tuple["Termination", ...]:
        return (self,)

    def met(self, p: Progress) -> bool:
        raise NotImplementedError

    def __or__(self, other: "Termination") -> "AnyOf":
        return AnyOf(*self.criteria, *other.criteria)


class AnyOf(Termination):
    """Stops when any of its criteria is met."""

    def __init__(self, *criteria: Termination):
        flat: list[Termination] = []
        for c in criteria:
            flat.extend(c.criteria)
        if not flat:
            raise ConfigError("a termination needs at least one criterion")
        self._criteria = tuple(flat)

    @property
    def criteria(self) -> tuple[Termination, ...]:
        return self._criteria

    def met(self, p: Progress) -> bool:
        return any(c.met(p) for c in self._criteria)

    def __repr__(self) -> str:
        return " | ".join(map(repr, self._criteria))


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{name} = {value!r} is invalid: must be a whole number >= 1")
    return value


@dataclass(frozen=True)
class MaxIterations(Termination):
    """Stop after ``n`` iterations (complete passes through the pipeline)."""

    n: int
    reason = "max_iterations"

    def __post_init__(self):
        _positive_int("iterations", self.n)

    def met(self, p: Progress) -> bool:
        return p.iteration >= self.n


@dataclass(frozen=True)
class MaxEvaluations(Termination):
    """Stop when ``n`` function evaluations are spent; never exceeded.

    The engine cuts the last batch so that exactly ``n`` rows are evaluated: the rows past the
    budget are not evaluated and keep cost ``inf``.
    """

    n: int
    reason = "max_evaluations"

    def __post_init__(self):
        _positive_int("evaluations", self.n)

    def met(self, p: Progress) -> bool:
        return p.evaluations >= self.n


@dataclass(frozen=True)
class TargetCost(Termination):
    """Stop once the best-so-far cost is at or below ``target``."""

    target: float
    reason = "target_cost"

    def __post_init__(self):
        if not math.isfinite(self.target):
            raise ConfigError(f"target = {self.target!r} is invalid: must be a finite number")

    def met(self, p: Progress) -> bool:
        return p.best_cost <= self.target


@dataclass(frozen=True)
class Stagnation(Termination):
    """Stop when the best-so-far has not improved for ``iterations`` iterations."""

    iterations: int
    reason = "stagnation"

    def __post_init__(self):
        _positive_int("stagnation", self.iterations)

    def met(self, p: Progress) -> bool:
        return p.iteration - p.last_improvement >= self.iterations


@dataclass(frozen=True)
class WallTime(Termination):
    """Stop after ``seconds`` of wall-clock time (checked after every iteration)."""

    seconds: float
    reason = "wall_time"

    def __post_init__(self):
        if not (self.seconds > 0 and math.isfinite(self.seconds)):
            raise ConfigError(f"seconds = {self.seconds!r} is invalid: must be a positive number")

    def met(self, p: Progress) -> bool:
        return time.perf_counter() - p.started >= self.seconds


def termination(
    iterations: int | None = None,
    evaluations: int | None = None,
    target: float | None = None,
    stagnation: int | None = None,
    seconds: float | None = None,
) -> Termination:
    """Build a combined criterion from keyword limits; at least one must be given."""
    parts: list[Termination] = []
    if iterations is not None:
        parts.append(MaxIterations(iterations))
    if evaluations is not None:
        parts.append(MaxEvaluations(evaluations))
    if target is not None:
        parts.append(TargetCost(target))
    if stagnation is not None:
        parts.append(Stagnation(stagnation))
    if seconds is not None:
        parts.append(WallTime(seconds))
    if not parts:
        raise ConfigError("no termination given: set iterations, evaluations, target, stagnation or seconds")
    return parts[0] if len(parts) == 1 else AnyOf(*parts)


def limits(term: Termination) -> tuple[int | None, int | None]:
    """The tightest ``(max_iterations, max_evaluations)`` in a criterion, ``None`` where absent."""
    its = [c.n for c in term.criteria if isinstance(c, MaxIterations)]
    fes = [c.n for c in term.criteria if isinstance(c, MaxEvaluations)]
    return (min(its) if its else None, min(fes) if fes else None)


__all__ = [
    "Termination", "AnyOf", "MaxIterations", "MaxEvaluations", "TargetCost", "Stagnation",
    "WallTime", "Progress", "termination", "limits",
]
