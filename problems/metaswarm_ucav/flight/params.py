"""The parameters of a flight (:class:`FlightParams`): when to replan, the budget, the estimator."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from metaswarm.base.limits import MAX_MAGNITUDE
from metaswarm.base.params import Params


class FlightParams(Params):
    """How a flight is flown and replanned. Every reading of the closed loop is a field here.

    ``replan_every = None`` is the open loop: one plan at take-off, flown to the end.
    """

    replan_every: float | None = Field(10.0, gt=0, description="time between periodic replans; None: plan once (open loop)")
    budget: int | None = Field(5000, ge=1, description="function evaluations per plan")
    initial_budget: int | None = Field(None, ge=1, description="function evaluations of the take-off plan; None: budget")
    budget_ms: float | None = Field(None, gt=0, description="wall-clock milliseconds per plan (with budget: whichever ends first)")
    check_every: float = Field(1.0, gt=0, description="time between observations of the zones (events are noticed then)")
    estimator_window: float = Field(1.0, gt=0, description="velocity estimate = displacement observed over this time / this time")
    on_popup: bool = Field(True, description="replan at once when a zone appears")
    on_conflict: bool = Field(True, description="replan at once when the plan's predicted inside length grows")
    conflict_tolerance: float = Field(0.5, ge=0, description="growth of the predicted L_inside (map units) that counts as a conflict")
    lead_distance: float | None = Field(None, gt=0, description="ℓ: the UCAV keeps its heading this far into a new plan; None: 2·R_min (1 if R_min = 0)")
    warm_share: float = Field(0.2, gt=0, le=1, description="share of a replan's population started at the previous plan")
    warm_jitter: float = Field(0.02, ge=0, description="std of the warm-start copies, as a share of the box span")
    sample_step: float = Field(0.5, gt=0, le=100, description="collision sampling step of the planner's cost (U12)")
    measure_step: float = Field(0.05, gt=0, le=10, description="time step at which the flown track is measured against the true world")
    certify_flown: bool = Field(True, description="the plans' cost also counts the fillet arcs the UCAV flies below the terrain (flight/clearance.py)")
    adopt: Literal["rule", "always"] = Field("rule", description="rule: a replan is flown only when the constraint method judges it better than the current route; always: every replan is flown")
    adopt_method: str = Field("feasibility", description="constraint method of that judgement (metaswarm.constraints: feasibility, penalty, epsilon, stochastic_ranking)")
    constraint_handling: str | None = Field(None, description="constraint method of each plan's search (feasibility, penalty, epsilon, stochastic_ranking; C5-C8); None: the paper's penalty in its per-constraint form (C4)")
    lead_halvings: int = Field(3, ge=0, le=20, description="the lead ℓ is halved up to this many times until Q → H is certified clear of the terrain")
    seed_raises: int = Field(6, ge=0, le=64, description="warm-start seed repair: altitudes raised by k·(z_max − z_min)/16, k = 1 … this, the best by the constraint method kept")
    uavs: int = Field(1, ge=1, le=16, description="UCAVs in the same world, planned by priority (flight/team.py)")
    team_spacing: float = Field(6.0, gt=0, description="sideways distance between the UCAVs' starts (and targets)")
    separation: float = Field(2.0, gt=0, description="minimum distance between two UCAVs at the same time")
    separation_step: float = Field(0.5, gt=0, le=10, description="time step of the planner's separation check")
    sensing_range: float | None = Field(None, gt=0, description="after take-off the UCAV sees only zones whose edge is within this distance (horizontal); None: all")
    position_noise: float = Field(0.0, ge=0, description="std of each coordinate of an observed zone center (drawn from the flight's seed and the time)")
    min_height: float = Field(0.0, ge=0, description="height above the terrain the flown track must keep (a constraint of every plan)")
    max_climb: float | None = Field(None, gt=0, lt=90, description="largest climb angle of a segment, degrees (a constraint); None: no limit")
    max_dive: float | None = Field(None, gt=0, lt=90, description="largest dive angle of a segment, degrees (a constraint); None: no limit")
    zone_margin: float = Field(0.0, ge=0, description="safety margin: the planner treats every zone as its radius + this (its plans, their adoption, the conflict check); the measured time inside zones stays on the true radii")
    encoding: Literal["cartesian", "spherical"] = Field("cartesian", description="decision vector of every plan: cartesian (lateral offsets and altitudes on the planes x'_k, Section 2.3) or spherical ((magnitude, elevation, azimuth) per segment, the SPSO benchmark's; flight/encoding.py)")
    latency: float = Field(0.0, ge=0, description="simulated time a replan takes: planned from where the UCAV will be, flown from then")
    warm_up: bool = Field(True, description="compile the cost and the algorithm on a tiny untimed run before the first timed plan")

    @model_validator(mode="after")
    def _budget(self) -> "FlightParams":
        if self.budget is None and self.budget_ms is None:
            raise ValueError("give a budget per plan: budget (evaluations) or budget_ms (milliseconds), or both")
        return self

    @field_validator("zone_margin")
    @classmethod
    def _sized(cls, v: float) -> float:
        if v > MAX_MAGNITUDE:
            raise ValueError(f"must be at most {MAX_MAGNITUDE:g} (as a scenario's lengths), got {v:g}")
        return v

    @field_validator("adopt_method", "constraint_handling")
    @classmethod
    def _known_method(cls, v: str | None) -> str | None:
        from metaswarm.constraints import BUILTIN_METHODS

        names = [m.name for m in BUILTIN_METHODS]
        if v is not None and v not in names:
            raise ValueError(f"unknown constraint method '{v}'; known: {', '.join(names)}")
        return v

    @property
    def closed_loop(self) -> bool:
        return self.replan_every is not None

    def lead_for(self, min_turn_radius: float) -> float:
        if self.lead_distance is not None:
            return self.lead_distance
        return 2.0 * min_turn_radius if min_turn_radius > 0 else 1.0
