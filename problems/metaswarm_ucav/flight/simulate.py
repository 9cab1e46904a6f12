"""The closed loop: fly the smoothed plan, observe the zones, replan from where the UCAV is.

:func:`fly` runs one flight. The UCAV flies the smoothed path (Section 5) of its current plan at
its constant speed (U4). Every ``check_every`` time units it observes the zones that exist
(:func:`observe`); it replans (closed loop only)

- every ``replan_every`` time units (``"periodic"``),
- at once when a zone has appeared since the last observation (``"pop-up"``),
- at once when the rest of the plan, evaluated against the zones as now observed, enters them
  for ``conflict_tolerance`` more map units than it does against the zones as the plan assumed
  them (``"conflict"``),

as long as T is more than ``2ℓ`` away horizontally (``ℓ`` the lead distance of
:mod:`.replan`). Planning takes no simulated time; its wall time is measured per plan, after
an untimed warm-up run that compiles the cost and the algorithm (``warm_up``). With ``latency``
a replan decided at ``t`` is planned from where the UCAV will be at ``t + latency`` (on its
current route, the zones seen at ``t`` propagated by their estimated velocities) and flown from
then.

**The vehicle and its sensors.** ``sensing_range`` and ``position_noise`` limit what
:func:`observe` sees after take-off; ``min_height`` (the certified envelope of the smoothed path
kept that far above the terrain), ``max_climb`` and ``max_dive`` (flight-path angles of the
segments, degrees) are constraints of every plan: ``P + excess`` in the planner's cost and a
part of the violation by which plans are judged (:func:`~.replan.verdicts`, :func:`judge_route`).
With ``zone_margin = m`` the planner models every zone as its radius ``+ m`` (:func:`~.sensing.with_margin`:
its plans, their adoption and the conflict check); the track is measured on the true radii.

**Adoption.** A replan is flown only when it is predicted better than the rest of the current
route (``adopt = "rule"``): both are judged as they would be flown (the smoothed path, sampled,
with its arcs certified against the terrain by :mod:`.clearance`) against the zones as now
observed, each as an ``(objective, violation)`` pair (:func:`~.replan.verdicts`), compared by
the constraint method ``adopt_method`` (feasibility by default: C6). Every attempt is recorded
(:attr:`Flight.attempts`) with the reason of the decision; a rejected plan resets what the
route is judged against (its conflict baseline) to the zones of that moment.

**The warm-start seed** (the rest of the previous route re-encoded) is judged by the same
method together with copies whose altitudes are raised in steps (``seed_raises``); the best
starts the replan's population.

**The estimator.** At ``t = 0`` the planner knows the scenario's model (the zones and velocities
the paper plans with). Later it sees each existing zone's current center ``c(t)`` and estimates
its velocity from the last observed displacement: ``(c(t) − c(t − w)) / w`` with ``w =
estimator_window``, over a shorter window after a pop-up appears (zero at its first sight).

Every plan is a fresh optimizer of the chosen algorithm (any registered one) with the budget per
plan, on the decision vector of ``encoding`` (Section 2.3's, or the spherical vector of
:mod:`.encoding`); a replan starts ``warm_share`` of its population at the rest of the previous
plan re-encoded on the new planes (:func:`~.replan.warm_started`). The seed of plan ``k`` derives
from the flight's seed and ``k``, so a flight is deterministic for a seed under an FE budget.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from metaswarm.tools.config import TerminationSpec
from metaswarm.base.errors import ConfigError

from ..cost import cost_model
from ..scenario import Scenario, Zone
from ..smoothing import SmoothedPath, smooth_path
from ..truth import Truth, World
from .params import FlightParams
from .replan import (FlownUcavProblem, ReplanProblem, arcs_under, belief_scenario, lead_distance, verdicts,
                     waypoints_for, warm_started)
from .routes import _decision, _fillets_ahead, _flown_fillets, _flown_route, _position, _track, judge_route, route_ahead
from .sensing import _propagated, observe, with_margin


@dataclass
class Plan:
    """One plan: made at ``time`` from ``start`` for a reason, its polyline and smoothed path."""

    index: int
    time: float
    reason: str
    start: np.ndarray
    waypoints: np.ndarray
    x: np.ndarray
    predicted_cost: float
    predicted_inside: float
    evaluations: int
    wall_ms: float
    zones: list[Zone]
    smoothed: SmoothedPath = field(repr=False)
    heading: np.ndarray | None = None    # unit direction of flight at ``start`` (None at take-off)
    flown: float = 0.0                   # distance flown before this plan
    lead: float | None = None            # the lead distance used (None at take-off)
    adopted: bool = True
    decision: str = "take-off"           # why it was adopted or not
    predicted: tuple[float, float] | None = None   # (objective, violation) of the plan as flown
    current: tuple[float, float] | None = None     # the same of the rest of the current route
    seed: dict | None = None             # the warm-start seed's judgement

    def to_dict(self) -> dict:
        return {"index": self.index, "time": self.time, "reason": self.reason, "start": self.start.tolist(),
                "waypoints": self.waypoints.tolist(), "x": self.x.tolist(), "predicted_cost": self.predicted_cost,
                "predicted_inside": self.predicted_inside, "evaluations": self.evaluations, "wall_ms": self.wall_ms,
                "zones": [z.model_dump(mode="json") for z in self.zones],
                "heading": None if self.heading is None else self.heading.tolist(), "flown": self.flown,
                "lead": self.lead, "adopted": self.adopted, "decision": self.decision,
                "predicted": None if self.predicted is None else list(self.predicted),
                "current": None if self.current is None else list(self.current), "seed": self.seed}


@dataclass
class Flight:
    """A flown flight: the plans flown, and the track ``times (N,)``, ``points (N, 3)``, ``plan_of (N,)``.

    ``attempts`` is every plan made, flown or not (``Plan.adopted``); ``route`` and ``sagitta``
    the flown track as chords of the smoothed paths with their sagittas (:mod:`.clearance`).
    """

    scenario: Scenario
    truth: Truth
    world: World
    params: FlightParams
    algorithm: str
    seed: int
    plans: list[Plan]
    times: np.ndarray
    points: np.ndarray
    plan_of: np.ndarray
    flown_fillets: tuple[int, int]  # (impossible, total) connections of the plans actually flown
    attempts: list[Plan] = field(default_factory=list)
    route: np.ndarray | None = None
    sagitta: np.ndarray | None = None

    def __post_init__(self):
        if self.route is None:   # a track given by its samples alone: its chords are straight
            self.route = self.points
            self.sagitta = np.zeros(max(self.points.shape[0] - 1, 0))
        if not self.attempts:
            self.attempts = list(self.plans)

    @property
    def duration(self) -> float:
        return float(self.times[-1])


def plan_seed(seed: int, k: int) -> int:
    """Seed of plan ``k`` of a flight with seed ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(k)]).generate_state(1, np.uint64)[0] >> np.uint64(1))



def _ahead(sm: SmoothedPath, d: float, pos: np.ndarray) -> np.ndarray:
    """The rest of a smoothed path from distance ``d`` (starting at ``pos``)."""
    return np.concatenate([pos[None], sm.points[sm.distance > d]])


def _inside_length(scenario: Scenario, start, zones, route: np.ndarray, sample_step: float) -> float:
    """Predicted ``L_inside`` of ``route`` (from ``start``, clock from now) among ``zones``."""
    if not zones or route.shape[0] < 2:
        return 0.0
    belief = belief_scenario(scenario, start, zones, scenario.max_length, 1)
    return float(cost_model(belief).terms(route[None], sample_step).L_inside[0])


def plan_problem(scenario: Scenario, zones: list[Zone], start, heading, flown: float, params: FlightParams,
                 separation=None):
    """The problem of a plan from ``start``: the scenario's own encoding at take-off (``heading``
    ``None``), else a :class:`~.replan.ReplanProblem` with ``D'`` waypoints; zones as believed,
    the range left after ``flown``; ``separation``: a team's :class:`~.team.SeparationCheck`.
    With ``encoding = "spherical"`` the same routes in the spherical vector (:mod:`.encoding`)."""
    start = np.asarray(start, dtype=float)
    T = scenario.target_point
    if params.encoding == "spherical":
        from .encoding import spherical_plan_problem

        return spherical_plan_problem(scenario, zones, start, heading, flown, params, separation)
    if heading is None:
        belief = belief_scenario(scenario, start, zones, scenario.max_length - flown, scenario.waypoints)
        problem = FlownUcavProblem(belief, params.sample_step, name=f"ucav-{scenario.name}")
        problem.certify_flown, problem.separation, problem.limits = params.certify_flown, separation, params
        return problem
    D = waypoints_for(scenario, math.hypot(T[0] - start[0], T[1] - start[1]))
    belief = belief_scenario(scenario, start, zones, scenario.max_length - flown, D)
    ell = lead_distance(scenario, start, heading, params.lead_for(scenario.ucav.min_turn_radius),
                        params.lead_halvings, params.sample_step)
    problem = ReplanProblem(belief, heading, ell, params.sample_step, name=f"ucav-{scenario.name}-replan",
                            certify_flown=params.certify_flown)
    problem.separation, problem.limits = separation, params
    return problem




def max_flight_time(scenario: Scenario) -> float:
    """The longest flight :func:`fly` simulates, ``4 · max_length / speed``: a UCAV that has not
    reached T by then is reported as lost (the bound every time step of a flight is sized against)."""
    return 4.0 * scenario.max_length / scenario.ucav.speed


def fly(scenario: Scenario, truth: Truth | None, algorithm, params: FlightParams, seed: int, registry=None,
        world: World | None = None, others: list | None = None) -> Flight:
    """Fly ``scenario`` in the world of ``truth`` (``None``: the world is the model), planning
    with ``algorithm`` (an :class:`~metaswarm.tools.config.AlgorithmSpec` or composed spec).
    ``world``: the true world, when it is not that of ``scenario`` and ``truth`` alone (a team);
    ``others``: the ``(times, points)`` tracks of higher-priority UCAVs to keep ``separation``
    from (:mod:`.team`)."""
    from .team import SeparationCheck

    from metaswarm.constraints import method_named
    from metaswarm.registry import get_registry

    registry = registry or get_registry()
    truth = truth if truth is not None else Truth()
    world = world if world is not None else World(scenario, truth)
    algorithm.build(registry)  # bad names and values fail before the flight
    speed = scenario.ucav.speed
    lead = params.lead_for(scenario.ucav.min_turn_radius)
    seconds = None if params.budget_ms is None else params.budget_ms / 1000.0
    termination = TerminationSpec(evaluations=params.budget, seconds=seconds).build()
    take_off = TerminationSpec(evaluations=params.initial_budget or params.budget, seconds=seconds).build()
    T = scenario.target_point
    plan_method = None if params.constraint_handling is None else method_named(params.constraint_handling)
    rule = method_named(params.adopt_method).make_rule(
        _RuleContext(scenario.penalty), np.random.default_rng(np.random.SeedSequence([int(seed), 2**31 - 1])))

    def warm_up():
        """One tiny untimed run on a replan-like problem: the compiled kernels of the cost and
        of the algorithm are built before any timed plan."""
        zones = observe(world, 0.0, params.estimator_window, prior=scenario)
        problem = plan_problem(scenario, zones, scenario.start_point, None, 0.0, params)
        optimizer = algorithm.build(registry)
        try:
            optimizer.run(problem, TerminationSpec(evaluations=1).build(), 0, constraint_handling=plan_method)
        except ConfigError:
            pass
        problem.terms(0.5 * (problem.lower + problem.upper))

    def seed_rows(problem, previous: tuple[np.ndarray, np.ndarray]):
        """The warm-start seed and its raised copies, judged by the rule; the best first."""
        X, dz = problem.raised_seeds(problem.encode_route(previous[0]), params.seed_raises)
        W = problem.polylines(X)
        certify = params.certify_flown or params.min_height > 0
        arcs = arcs_under(problem.scenario, W, params.sample_step, params.min_height) if certify else None
        f, v = verdicts(problem.cost, W, params.sample_step, arcs, problem.separation, params)
        order = rule.order(f, v)
        best = int(order[0])
        info = {"violation": float(v[0]), "objective": float(f[0]), "raised_by": float(best * dz),
                "chosen_violation": float(v[best]), "chosen_objective": float(f[best])}
        return X[order], info, X.shape[0]

    def separation_at(t: float):
        if not others:
            return None
        return SeparationCheck(others, params.separation, speed, t, params.separation_step)

    def seen(t: float, Q) -> list[Zone]:
        """The zones as the planner models them at ``t``: as observed, each radius ``+ zone_margin``."""
        return with_margin(observe(world, t, params.estimator_window, prior=scenario, position=Q,
                                   sensing_range=params.sensing_range, noise=params.position_noise, seed=seed),
                           params.zone_margin)

    def make_plan(k: int, t: float, Q: np.ndarray, heading, previous, reason: str, flown: float,
                  observed_at: float | None = None) -> Plan:
        if observed_at is None or observed_at == t:
            zones = seen(t, Q)
        else:   # planned during the latency: the zones seen then, propagated to when the plan starts
            zones = _propagated(seen(observed_at, Q), t - observed_at)
        separation = separation_at(t)
        problem = plan_problem(scenario, zones, Q, heading, flown, params, separation)
        optimizer = algorithm.build(registry)
        seed_info, extra = None, 0
        if previous is not None:
            rows, seed_info, extra = seed_rows(problem, previous)
            warm_started(optimizer, rows[:1], share=params.warm_share, jitter=params.warm_jitter)
        t0 = time.perf_counter()
        result = optimizer.run(problem, termination if k else take_off, plan_seed(seed, k),
                               constraint_handling=plan_method)
        wall_ms = 1000.0 * (time.perf_counter() - t0)
        W = problem.decode(result.best_x).waypoints
        sm = smooth_path(W, min_turn_radius=scenario.ucav.min_turn_radius, speed=speed, spacing=0.25)
        terms = problem.terms(result.best_x)
        # the predicted cost is the paper's penalised cost (Eq. 2 with the flown terms) under every method
        cost = float(result.best_cost) if plan_method is None else float(problem.total(result.best_x)[0])
        plan = Plan(k, t, reason, Q.copy(), W, result.best_x.copy(), cost,
                    float(terms.L_inside[0]), int(result.evaluations) + extra, wall_ms, zones, sm,
                    None if heading is None else np.asarray(heading, dtype=float), float(flown),
                    lead=getattr(problem, "lead_distance", None), seed=seed_info)
        bad = sum(not f.possible for f in sm.fillets)
        plan.predicted = judge_route(scenario, zones, Q, flown, sm.points, sm.sagitta, (bad, len(sm.fillets)),
                                     params, at_start=heading is None, separation=separation)
        return plan

    if params.warm_up:
        warm_up()
    plans = [make_plan(0, 0.0, scenario.start_point, None, None, "take-off", 0.0)]
    attempts = [plans[0]]
    switch_times = [0.0]
    flown_before = [0.0]     # distance flown when each plan started
    baseline = (plans[0].zones, 0.0)    # the zones the current route was last judged against, and when
    last_attempt = 0.0
    t = last_seen = 0.0
    arrived = None
    max_time = max_flight_time(scenario)
    while arrived is None:
        plan = plans[-1]
        t_next = t + params.check_every
        d_next = speed * (t_next - plan.time)
        if d_next >= plan.smoothed.length:
            arrived = plan.time + plan.smoothed.length / speed
            break
        if t_next > max_time:
            raise ConfigError(f"flight: the UCAV has not reached T after {max_time:g} time units")
        popped = bool(((world.appears > last_seen) & (world.appears <= t_next)).any())
        t = last_seen = t_next
        if not params.closed_loop:
            continue
        Q, h = _position(plan.smoothed, d_next)
        if math.hypot(T[0] - Q[0], T[1] - Q[1]) <= 2.0 * lead:
            continue
        reason = None
        if popped and params.on_popup:
            reason = "pop-up"
        elif t - last_attempt >= params.replan_every - 1e-9:
            reason = "periodic"
        elif params.on_conflict:
            route = _ahead(plan.smoothed, d_next, Q)
            now = _inside_length(scenario, Q, seen(t, Q), route, params.sample_step)
            assumed = _inside_length(scenario, Q, _propagated(baseline[0], t - baseline[1]), route, params.sample_step)
            if now > assumed + params.conflict_tolerance:
                reason = "conflict"
        if reason is None:
            continue
        observed_at = t
        if params.latency > 0:   # planned now, flown from where the UCAV is when the plan is ready
            d_next += speed * params.latency
            if d_next >= plan.smoothed.length:
                continue
            t += params.latency
            Q, h = _position(plan.smoothed, d_next)
        flown = flown_before[-1] + d_next
        ahead = route_ahead(plan.smoothed, d_next, Q)
        candidate = make_plan(len(attempts), t, Q, h, ahead, reason, flown, observed_at)
        candidate.current = judge_route(scenario, candidate.zones, Q, flown, *ahead,
                                        _fillets_ahead(plan.smoothed, d_next), params, separation=separation_at(t))
        last_attempt = t
        attempts.append(candidate)
        if params.adopt == "always":
            adopt = True
            candidate.decision = "adopted (adopt = always)"
        else:
            adopt = bool(rule.better(candidate.predicted[0], candidate.predicted[1],
                                     candidate.current[0], candidate.current[1]))
            candidate.decision = _decision(adopt, candidate.predicted, candidate.current, params.adopt_method)
        candidate.adopted = adopt
        if not adopt:
            baseline = (candidate.zones, t)
            continue
        candidate.index = len(plans)
        plans.append(candidate)
        baseline = (candidate.zones, t)
        switch_times.append(t)
        flown_before.append(flown)

    times, points, plan_of = _track(plans, switch_times, arrived, speed, params.measure_step)
    route, sagitta = _flown_route(plans, switch_times, arrived, speed)
    return Flight(scenario, truth, world, params, getattr(algorithm, "label", str(algorithm)), int(seed), plans,
                  times, points, plan_of, _flown_fillets(plans, switch_times, arrived, speed), attempts, route, sagitta)


class _RuleContext:
    """What a constraint method reads of a problem when it makes its rule (the penalty's ``P``)."""

    def __init__(self, penalty_factor: float):
        self.penalty_factor = float(penalty_factor)





