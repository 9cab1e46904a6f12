"""Operators, pipelines and schedules: how algorithms are composed.

An :class:`Operator` is one small step (one paper equation group) on the explicit
:class:`~metaswarm.state.SwarmState`. A :class:`Pipeline` is a sequence of operators and
:data:`EVALUATE` markers; one pass through it is one iteration. A :class:`Schedule` runs
pipelines in phases (basic PIO runs map and compass, then landmark).

The engine (:class:`~metaswarm.optimizer.Optimizer`) interprets the pipeline: it applies each
operator's returned fields to the state and, at each :data:`EVALUATE`, hands the positions out
for evaluation, so it alone counts FEs, keeps the best-so-far and can suspend for ask/tell.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Union

from pydantic import BaseModel, ConfigDict, ValidationError

from .errors import ConfigError, config_error
from .state import RunContext, SwarmState


class NoParams(BaseModel):
    """Hyperparameters of an operator that has none."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class Operator:
    """Base class of operators.

    Subclasses set ``name`` (registry name), ``description`` (one line) and ``Params`` (a
    pydantic model of the hyperparameters with their defaults and allowed ranges), and
    implement :meth:`step`; :meth:`setup` is optional.

    ``Operator(**hyperparameters)`` validates the hyperparameters once, here, and raises
    :class:`~metaswarm.errors.ConfigError` naming the field, the value and what is allowed.
    The validated values are ``self.params``.

    Contract (checked by :func:`metaswarm.testing.check_operator`): ``step`` keeps shapes and
    dtypes, modifies neither the state, its arrays nor the context, keeps no run state on the
    operator object, draws its randomness from ``ctx.rng`` (its output changes with that seed
    unless it declares ``deterministic``), and works for ``n = 1`` and ``d = 1``. Operators on
    the hot path also use no per-individual Python loop (a review matter: no test can see it).
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[BaseModel]] = NoParams
    #: State fields this operator reads beyond the standard ones (``X``, ``costs``, ``best_x``,
    #: ``best_cost``, ``iteration``, ``evaluations``). A pipeline in which no earlier step (or
    #: any operator's ``setup``) provides them is rejected when it is built.
    requires: ClassVar[tuple[str, ...]] = ()
    #: State fields ``step`` or ``setup`` may return.
    provides: ClassVar[tuple[str, ...]] = ("X",)
    #: Fields it provides that hold one row per individual (they follow their individual when a
    #: population is sorted or shrunk).
    per_individual: ClassVar[tuple[str, ...]] = ()
    #: True if ``step`` may change the number of individuals (initialisation; landmark halving, Eq. 18).
    resizes_population: ClassVar[bool] = False
    #: True if ``step`` always returns positions inside the box (boundary handling).
    keeps_in_bounds: ClassVar[bool] = False
    #: True if ``step`` draws no random numbers: its output is a function of the state and the
    #: context's bounds alone (clipping, greedy selection). Otherwise it must draw from ``ctx.rng``.
    deterministic: ClassVar[bool] = False
    #: State fields ``setup`` returns (available from the first iteration on).
    setup_provides: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **params: Any):
        from .validation import check_plain_data, reject_bools

        reject_bools(self.Params, params, f"operator '{self.name or type(self).__name__}'")
        try:
            self.params = self.Params(**params)
        except ValidationError as exc:
            raise config_error(f"operator '{self.name or type(self).__name__}'", exc, self.Params.model_fields) from None
        check_plain_data(self.params.model_dump(), f"operator '{self.name or type(self).__name__}'")

    def setup(self, state: SwarmState, ctx: RunContext) -> Mapping[str, Any] | None:
        """Fields to add once, after the initial population is evaluated (e.g. personal bests)."""
        return None

    def step(self, state: SwarmState, ctx: RunContext) -> Mapping[str, Any]:
        """Return the new values of the fields this step changes (e.g. ``{"X": ..., "V": ...}``)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.model_dump().items())
        return f"{type(self).__name__}({args})"

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.params == other.params  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self), tuple(self.params.model_dump().items())))


STANDARD_FIELDS = frozenset({"X", "costs", "best_x", "best_cost", "iteration", "evaluations"})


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
    """Every field with one row per individual in a run of these pipelines."""
    fields = {"X", "costs"}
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

    >>> from metaswarm.operator import Schedule, Phase, Pipeline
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
