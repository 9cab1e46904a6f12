"""Building blocks for hyperparameter models shared by algorithm plugins.

An algorithm's parameter model inherits the ``Params`` models of its operators (so every
range is declared once) and :class:`SwarmParams`; :func:`configured` then builds the
operators from the algorithm's validated values, refusing a field that two operators share
unless the algorithm says so.

Reading sets (spec A19a–A19i): ``readings = "literal"`` selects a named set of parameter values at
once (the first readings of the paper); fields given explicitly beside it win. A reading set
is just a dict of parameter values, declared by the parameter model as ``reading_sets``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, Field, field_validator, model_validator

from metaswarm.blocks.boundary import VelocityReset, boundary_operator
from metaswarm.base.errors import ConfigError
from metaswarm.core.initialization import UniformInit
from metaswarm.core.pipeline import EVALUATE, Pipeline
from metaswarm.core.operator import Operator
from metaswarm.base.params import Params

#: Names of the boundary handlers (spec A2); see :mod:`metaswarm.blocks.boundary`.
Boundary = Literal["random_reinit", "clip", "reflect"]


class SwarmParams(Params):
    """What every population-based algorithm takes: ``Np``, the planned length ``Nc``, boundary handling.

    The default population is the paper's ``Np = 150`` (spec A7, A8), used for every algorithm
    of the comparison. The default boundary handling is random re-initialisation for every
    algorithm alike (A2 revised); ``readings = "literal"`` selects the first readings.
    """

    #: Named reading sets: name → parameter values it stands for (only fields of the model).
    reading_sets: ClassVar[dict[str, dict[str, Any]]] = {"default": {}, "literal": {"boundary": "clip"}}

    readings: str = Field(
        "default",
        description="named set of readings (A19a–A19i): 'default' or 'literal' (the first readings: clip, scalar rand)",
    )
    population_size: int = Field(150, ge=2, description="population size Np")
    planned_iterations: int = Field(
        200, ge=1,
        description="Nc, the planned length, used when the termination has no iteration or FE budget (A17)",
    )
    boundary: Boundary = Field("random_reinit", description="boundary handling after every move (A2)")
    boundary_velocity: VelocityReset = Field(
        "keep", description="velocity of a component the boundary handling moved: keep, zero or reverse (A19c)"
    )

    @model_validator(mode="before")
    @classmethod
    def _apply_reading_set(cls, data: Any) -> Any:
        if not isinstance(data, dict) or "readings" not in data:
            return data
        name = data["readings"]
        if not isinstance(name, str) or name not in cls.reading_sets:
            return data  # the field's own check names the choices
        return {**cls.reading_sets[name], **data}

    @field_validator("readings")
    @classmethod
    def _known_reading_set(cls, name: str) -> str:
        if name not in cls.reading_sets:
            raise ValueError(f"choose one of {', '.join(cls.reading_sets)}")
        return name

    def bound(self) -> Operator:
        """The boundary operator these parameters choose (``boundary``, ``boundary_velocity``)."""
        return boundary_operator(self.boundary, self.boundary_velocity)


class VelocitySwarmParams(SwarmParams):
    """A swarm with velocities (PIO, PPPIO, PSO): adds the initial velocity scale (spec A5, A19i)."""

    velocity_scale: float = Field(
        0.1, ge=0, description="initial velocities uniform in ±scale·(ub − lb) (A5): 0.1, or 0, or 1"
    )

    def initialization(self) -> Pipeline:
        """Uniform positions and velocities ``±velocity_scale·span``, then evaluate (A5)."""
        return Pipeline(UniformInit(population_size=self.population_size, velocity_scale=self.velocity_scale), EVALUATE)


def configured(params: BaseModel, *operator_classes: type[Operator], shared: Iterable[str] = ()) -> tuple[Operator, ...]:
    """One operator per class, each with its hyperparameters taken from an algorithm's ``params``.

    The algorithm's model inherits the operators' ``Params``, so every field is there with the
    same default and range, and the values are matched by field name. A field name that two of
    the classes have would make one value silently set both: that is refused with a
    :class:`ConfigError` naming both operators, unless the algorithm lists the name in
    ``shared`` (one reading meant for both, e.g. the ``rand`` shape of Eqs. 16 and 26, A3).
    Pass every operator of the algorithm in one call, so the check sees them all.
    """
    shared = frozenset(shared)
    owner: dict[str, type[Operator]] = {}
    for cls in operator_classes:
        for name in cls.Params.model_fields:
            if name in owner and name not in shared:
                raise ConfigError(
                    f"operators '{owner[name].name}' and '{cls.name}' both have a parameter '{name}': one value "
                    f"would set both; list it in shared= if they are meant to share it, or rename one"
                )
            owner.setdefault(name, cls)
    unused = sorted(n for n in shared if sum(n in c.Params.model_fields for c in operator_classes) < 2)
    if unused:
        raise ConfigError(f"shared= names {', '.join(unused)}, which fewer than two of the operators have")
    return tuple(cls(**{name: getattr(params, name) for name in cls.Params.model_fields}) for cls in operator_classes)
