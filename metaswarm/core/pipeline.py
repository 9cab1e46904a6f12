"""Pipelines and schedules: how operators compose into an algorithm.

A :class:`Pipeline` is a sequence of operators and :data:`EVALUATE` markers; one pass through it
is one iteration. A :class:`Schedule` runs pipelines in phases (basic PIO runs map and compass,
then landmark). The engine (:mod:`metaswarm.core.engine`) interprets a pipeline: it applies each
operator's returned fields to the state and, at each :data:`EVALUATE`, hands the positions out
for evaluation, so it alone counts FEs, keeps the best-so-far and can suspend for ask/tell.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Union

from metaswarm.base.errors import ConfigError
from metaswarm.core.operator import Operator
from metaswarm.core.state import STANDARD_FIELDS

def check_fields(init: "Pipeline", schedule: "Schedule") -> None:
    """Raise :class:`ConfigError` if an operator reads a field no earlier step provides."""
    available = set(STANDARD_FIELDS)
    for op in init.operators:
        available.update(op.provides)
    for op in schedule.operators:  # setup() of every operator runs before iteration 1
        available.update(getattr(op, "setup_provides", ()))
    for phase in schedule.phases:
        for op in phase.pipeline.operators:
            missing = [f for f in op.requires if f not in available]
            if missing:
                raise ConfigError(
                    f"operator '{op.name}' reads state field(s) {', '.join(missing)} that no earlier step "
                    f"provides; put an operator that provides them before it"
                )
            available.update(op.provides)


def per_individual_fields(init: "Pipeline", schedule: "Schedule") -> frozenset:
    """Every field with one row per individual in a run of these pipelines (with ``violation``,
    which a constrained run's state holds beside ``costs``, C1)."""
    fields = {"X", "costs", "violation"}
    for op in init.operators + schedule.operators:
        fields.update(op.per_individual)
    return frozenset(fields)


class Evaluate:
    """Pipeline marker: evaluate ``state.X`` here. Interpreted by the engine, not an operator."""

    name = "evaluate"

    def __repr__(self) -> str:
        return "EVALUATE"

    def __eq__(self, other: object) -> bool:
        return type(other) is Evaluate

    def __hash__(self) -> int:
        return hash(Evaluate)

    def __reduce__(self):
        return (_evaluate_marker, ())


EVALUATE = Evaluate()


def _evaluate_marker() -> Evaluate:
    return EVALUATE


Step = Union[Operator, Evaluate]


class Pipeline:
    """An ordered sequence of operators and :data:`EVALUATE` markers; one pass is one iteration.

    Pipelines nest and concatenate: ``Pipeline(a, Pipeline(b, EVALUATE))`` equals
    ``Pipeline(a, b, EVALUATE)``, and ``p + q`` runs ``p`` then ``q``.
    """

    __slots__ = ("steps",)

    def __init__(self, *steps: Step | "Pipeline"):
        flat: list[Step] = []
        for s in steps:
            if isinstance(s, Pipeline):
                flat.extend(s.steps)
            elif isinstance(s, (Operator, Evaluate)):
                flat.append(s)
            else:
                raise TypeError(f"a pipeline step must be an Operator or EVALUATE, not {type(s).__name__}")
        self.steps: tuple[Step, ...] = tuple(flat)

    @property
    def operators(self) -> tuple[Operator, ...]:
        return tuple(s for s in self.steps if isinstance(s, Operator))

    @property
    def evaluations_per_pass(self) -> int:
        """Number of :data:`EVALUATE` markers, i.e. population evaluations per iteration."""
        return sum(1 for s in self.steps if type(s) is Evaluate)

    def __add__(self, other: "Pipeline | Step") -> "Pipeline":
        return Pipeline(self, other)

    def __iter__(self) -> Iterator[Step]:
        return iter(self.steps)

    def __len__(self) -> int:
        return len(self.steps)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Pipeline) and self.steps == other.steps

    def __repr__(self) -> str:
        return "Pipeline(" + ", ".join(map(repr, self.steps)) + ")"

    def __getstate__(self):
        return self.steps

    def __setstate__(self, steps):
        self.steps = steps


def chain(*steps: Step | Pipeline) -> Pipeline:
    """Compose steps into a :class:`Pipeline` (``chain(a, b, EVALUATE)``)."""
    return Pipeline(*steps)


@dataclass(frozen=True)
class Phase:
    """A pipeline run for part of a schedule.

    The length is either ``iterations`` (fixed) or ``share`` of the run's planned length
    ``Nc`` (rounded). The last phase of a schedule may leave both unset and then runs until
    the run terminates; if it has a length, the run ends with it (stop reason
    ``schedule_complete``), even where an FE budget is left unspent (spec A18).
    """

    pipeline: Pipeline
    share: float | None = None
    iterations: int | None = None

    def __post_init__(self):
        if not isinstance(self.pipeline, Pipeline):
            object.__setattr__(self, "pipeline", Pipeline(self.pipeline))
        if self.share is not None and self.iterations is not None:
            raise ConfigError("a phase has either a share of the planned iterations or a fixed iteration count, not both")
        if self.share is not None and not (0 < self.share <= 1):
            raise ConfigError(f"phase share = {self.share!r} is invalid: must be in (0, 1]")
        if self.iterations is not None and self.iterations < 1:
            raise ConfigError(f"phase iterations = {self.iterations!r} is invalid: must be >= 1")


class Schedule:
    """Phases run one after the other; the last phase continues until termination.

    >>> from metaswarm.core.pipeline import Schedule, Phase, Pipeline
    >>> Schedule([Phase(Pipeline(), share=0.75), Phase(Pipeline())]).phase_ends(200)
    [150]
    """

    def __init__(self, phases: Iterable[Phase | Pipeline]):
        self.phases: tuple[Phase, ...] = tuple(p if isinstance(p, Phase) else Phase(p) for p in phases)
        if not self.phases:
            raise ConfigError("a schedule needs at least one phase")

    @classmethod
    def of(cls, obj: "Schedule | Pipeline | Iterable[Step]") -> "Schedule":
        if isinstance(obj, Schedule):
            return obj
        if isinstance(obj, Pipeline):
            return cls([Phase(obj)])
        return cls([Phase(Pipeline(*obj))])

    def phase_ends(self, planned_iterations: int) -> list[int]:
        """Last iteration of every phase but the final one, for a run of ``planned_iterations``."""
        ends, total = [], 0
        for phase in self.phases[:-1]:
            if phase.iterations is not None:
                total += phase.iterations
            elif phase.share is not None:
                total += max(1, round(phase.share * planned_iterations))
            else:
                raise ConfigError("only the last phase of a schedule may run without a length")
            ends.append(total)
        return ends

    def total_length(self, planned_iterations: int) -> int | None:
        """Iterations until the last phase ends, or ``None`` if it runs until termination."""
        last = self.phases[-1]
        if last.iterations is None and last.share is None:
            return None
        ends = self.phase_ends(planned_iterations)
        start = ends[-1] if ends else 0
        if last.iterations is not None:
            return start + last.iterations
        return start + max(1, round(last.share * planned_iterations))

    @property
    def operators(self) -> tuple[Operator, ...]:
        return tuple(op for phase in self.phases for op in phase.pipeline.operators)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Schedule) and self.phases == other.phases

    def __repr__(self) -> str:
        return f"Schedule({list(self.phases)!r})"
