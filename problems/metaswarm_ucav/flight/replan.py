"""The problem a replan solves, the re-encoding of the previous plan, and the warm-started swarm.

A replan at time ``t`` from the UCAV's position ``Q`` with (3D, unit) heading ``h`` plans the
rest of the route to T on a *belief* scenario: the zones as the planner sees them at ``t``
(:func:`belief_scenario`), on a clock that starts at ``t``.

**The heading.** The route is ``Q → H → w_1 … w_D' → T`` with the *lead point* ``H = Q + ℓ·h``
(``ℓ = lead_distance``): the UCAV keeps its heading for ``ℓ`` while it turns onto the new plan.
The connection at ``H`` is an ordinary interior connection of the polyline, so the smoothing
term of Eq. (2) (``R_H >= R_min``, Eq. 32) is the turn-radius constraint *with the current
heading*, and the smoothed path (Section 5) leaves ``Q`` tangent to ``h``: the flown track has
no kink where the plan changes. ``H`` is never moved: when the segment ``Q → H`` is not certified
clear of the terrain the lead is halved (up to ``lead_halvings`` times, :func:`lead_distance`),
and if it is still not clear the cost counts it below the terrain, as any other segment.

**What is flown.** With ``certify_flown`` the plan's cost also counts the fillet arcs of its
smoothed path below the terrain (:mod:`.clearance`), in the form of ``C_collision`` (Eq. 11):
``P + L_under,arcs / L_traj`` when ``L_under,arcs > 0`` (:func:`flown_penalty`), so that the
planner's certificate covers what the UCAV flies. Like the scenario's own three terms, it is an
inequality constraint of the plan (:func:`flown_constraints`, spec C4), with a team's separation
and the vehicle limits: the paper's penalty ranks plans by default, and a flight's
``constraint_handling`` may name another method. :func:`verdicts` gives each row the
``(objective, violation)`` pair by which a flight compares plans under its constraint method.

**The decision vector** of :class:`ReplanProblem` is that of Section 2.3 on the segment
``H → T``: ``D'`` waypoints on the planes ``x'_k = k·|H'T'|/(D'+1)`` with their lateral offsets
and altitudes (U8, U9, U7), decoded by a :class:`~metaswarm_ucav.problem.UcavProblem` of the lead
scenario (start ``H``). The cost is Eq. (2) of the whole polyline from ``Q``, by the cost model of
the belief scenario (start ``Q``): ``CostModel.terms`` unchanged.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from metaswarm import EVALUATE, Operator, Pipeline, Problem
from metaswarm.base.params import Params
from metaswarm.constraints import Evaluation, Penalty

from ..cost import cost_model
from ..problem import Polyline, UcavProblem
from ..scenario import Scenario, UcavSettings, Zone
from .clearance import arc_chord_mask, certified_under, fillet_chords


def belief_scenario(scenario: Scenario, start, zones: list[Zone], remaining_range: float, waypoints: int) -> Scenario:
    """The scenario a replan sees: ``start`` (3D), the same T, terrain and vehicle, the believed
    ``zones`` (centers now, estimated velocities) and the range left (U6).

    It is built from a validated scenario without re-running the scenario's checks: the UCAV or
    T may lie inside a zone at the moment of a replan (the cost then counts it, U10).
    ``max_length_factor`` is the remaining range over the new ``L_ST`` (at least 1).
    """
    start = tuple(float(v) for v in start)
    target = scenario.target_point
    l_st = float(np.linalg.norm(target - np.asarray(start)))
    factor = max(1.0, remaining_range / l_st) if l_st > 0 else 1.0
    ucav = UcavSettings.model_construct(speed=scenario.ucav.speed, min_turn_radius=scenario.ucav.min_turn_radius,
                                        max_length_factor=factor)
    fields = {**dict(scenario), "start": start, "target": tuple(float(v) for v in target), "zones": tuple(zones),
              "ucav": ucav, "waypoints": int(waypoints), "name": scenario.name, "truth": None}
    return Scenario.model_construct(**fields)


def arcs_under(scenario: Scenario, W: np.ndarray, sample_step: float, min_height: float = 0.0) -> np.ndarray:
    """Certified length of the fillet arcs of each polyline ``W (n, p, 3)`` below the terrain
    (the straight parts are the cost model's); with ``min_height > 0`` of the whole smoothed path
    below ``min_height`` above the terrain."""
    points, sagitta = fillet_chords(W)
    return certified_under(scenario.terrain_model, points, sagitta, sample_step, scenario.terrain.clearance_tolerance,
                           only=None if min_height > 0 else arc_chord_mask(W.shape[1]), height=min_height)


def climb_violation(W: np.ndarray, max_climb: float | None, max_dive: float | None) -> np.ndarray:
    """Per polyline ``W (n, p, 3)``: the largest excess (radians) of a segment's climb angle over
    ``max_climb`` or of its dive angle over ``max_dive`` (degrees; ``None``: no limit), 0 if none.
    Segments shorter than 1e-9 have no angle."""
    D = np.diff(W, axis=1)
    gamma = np.arctan2(D[..., 2], np.hypot(D[..., 0], D[..., 1]))
    gamma[np.linalg.norm(D, axis=2) <= 1e-9] = 0.0    # (rounding between coinciding points has no angle)
    excess = np.zeros(gamma.shape)
    if max_climb is not None:
        excess = np.maximum(excess, gamma - math.radians(max_climb))
    if max_dive is not None:
        excess = np.maximum(excess, -gamma - math.radians(max_dive))
    return excess.max(axis=1, initial=0.0)


def vehicle_penalty(scenario: Scenario, W: np.ndarray, limits) -> np.ndarray:
    """``P + excess`` where :func:`climb_violation` of ``limits`` (``max_climb``, ``max_dive``) is positive."""
    if limits is None or (limits.max_climb is None and limits.max_dive is None):
        return np.zeros(W.shape[0])
    v = climb_violation(W, limits.max_climb, limits.max_dive)
    return np.where(v > 0, scenario.penalty + v, 0.0)


def flown_penalty(scenario: Scenario, W: np.ndarray, sample_step: float, min_height: float = 0.0) -> np.ndarray:
    """``P + L_under,arcs / L_traj`` where the arcs of the smoothed path dip below the terrain
    (or the smoothed path below ``min_height``), else 0."""
    under = arcs_under(scenario, W, sample_step, min_height)
    L = np.linalg.norm(np.diff(W, axis=1), axis=2).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(under > 0, scenario.penalty + under / L, 0.0)


def verdicts(cost, W: np.ndarray, sample_step: float, arcs: np.ndarray | None = None,
             separation=None, limits=None) -> tuple[np.ndarray, np.ndarray]:
    """``(objective, violation)`` of each polyline of ``W`` by the cost model ``cost``: the
    objective ``C_length + C_altitude + C_danger`` (``C_power`` is 0 or a penalty), the violation ``L_under / L_traj +
    L_nf / L_traj + N_impossible / N_total`` (the parts of the penalty terms of Eqs. 6, 11 and
    13 that follow ``P``), ``L_under`` with the fillet arcs ``arcs`` (certified lengths) added,
    a team's separation shortfall (``separation``, :class:`~.team.SeparationCheck`) and the climb
    and dive excess (``limits``: :func:`climb_violation`)."""
    terms = cost.terms(W, sample_step)
    f = terms.length + terms.altitude + terms.danger
    under = terms.L_under + (0.0 if arcs is None else arcs)
    v = (under + terms.L_nf) / terms.L_traj + terms.N_impossible / np.maximum(terms.N_total, 1)
    if separation is not None:
        v = v + separation.shortfall(W)
    if limits is not None:
        v = v + climb_violation(W, limits.max_climb, limits.max_dive)
    return f, v


def lead_distance(scenario: Scenario, Q, heading, lead: float, halvings: int, sample_step: float) -> float:
    """The lead ``ℓ`` (halved up to ``halvings`` times) for which ``Q → Q + ℓ·h`` is certified
    clear of the terrain; the shortest one tried if none is."""
    Q = np.asarray(Q, dtype=float)
    h = np.asarray(heading, dtype=float) / np.linalg.norm(heading)
    tolerance = scenario.terrain.clearance_tolerance
    for k in range(halvings + 1):
        ell = lead / 2 ** k
        seg = np.stack([Q, Q + ell * h])[None]
        under, _ = scenario.terrain_model.under_length(seg[:, 0], seg[:, 1], sample_step, tolerance=tolerance,
                                                       with_error=False)
        if under[0] == 0:
            return ell
    return ell


def separation_penalty(scenario: Scenario, separation, W: np.ndarray) -> np.ndarray:
    """``P + shortfall`` where a team's separation check (:class:`~.team.SeparationCheck`) fails, else 0."""
    if separation is None:
        return np.zeros(W.shape[0])
    short = separation.shortfall(W)
    return np.where(short > 0, scenario.penalty + short, 0.0)


#: The constraints a plan adds to the three of the scenario (C4), in this order: the fillet arcs
#: below the terrain (or below ``min_height``), a team's separation, the climb and dive limits.
FLOWN_CONSTRAINT_KEYS = ("arcs_under", "separation", "climb")


def flown_constraints(scenario: Scenario, W: np.ndarray, sample_step: float, *, certify_flown: bool,
                      separation=None, limits=None) -> np.ndarray:
    """``(n, 3)`` constraint values (met when ``<= 0``) of the polylines ``W``, columns
    :data:`FLOWN_CONSTRAINT_KEYS`: ``L_under,arcs / L_traj`` (with ``certify_flown`` or
    ``min_height > 0``), the separation shortfall, the climb/dive excess. Added to the cost in the
    paper's penalty form, ``P + g_j`` per violated column, they are :func:`flown_penalty`,
    :func:`separation_penalty` and :func:`vehicle_penalty`."""
    n = W.shape[0]
    G = np.zeros((n, 3))
    h = 0.0 if limits is None else limits.min_height
    if certify_flown or h > 0:
        under = arcs_under(scenario, W, sample_step, h)
        L = np.linalg.norm(np.diff(W, axis=1), axis=2).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            G[:, 0] = np.where(under > 0, under / L, 0.0)
    if separation is not None:
        G[:, 1] = np.maximum(separation.shortfall(W), 0.0)
    if limits is not None and (limits.max_climb is not None or limits.max_dive is not None):
        G[:, 2] = climb_violation(W, limits.max_climb, limits.max_dive)
    return G


class _FlownConstraints:
    """The constrained form (C1, C4) of a plan's problem: the objective ``C_length + C_altitude +
    C_danger`` and six inequality constraints, the scenario's three
    (:data:`~metaswarm_ucav.cost.CONSTRAINT_KEYS`) then :data:`FLOWN_CONSTRAINT_KEYS`. The default
    method is the paper's penalty in its per-constraint form, so a plan ranks by
    :meth:`total` bit for bit unless the flight names another method (``constraint_handling``)."""

    n_ieq = 6
    penalty_form = "constraint"

    def evaluate(self, X: np.ndarray) -> Evaluation:
        W = self.polylines(X)
        objective, G = self.cost.constrained(W, self.sample_step)
        flown = flown_constraints(self.scenario, W, self.sample_step, certify_flown=self.certify_flown,
                                  separation=self.separation, limits=self.limits)
        return Evaluation(objective, np.concatenate([G, flown], axis=1))

    def total(self, X) -> np.ndarray:
        """The penalised cost of each row, ``P + g_j`` added for each violated constraint in their
        order: Eq. (2) plus :func:`flown_penalty`, :func:`separation_penalty` and
        :func:`vehicle_penalty`, bit for bit."""
        ev = self.evaluate(np.atleast_2d(np.asarray(X, dtype=float)))
        return self.cost.penalised(ev.costs, ev.ineq)


class FlownUcavProblem(_FlownConstraints, UcavProblem):
    """The take-off plan: :class:`UcavProblem` whose constraints also hold the fillet arcs below
    the terrain with ``certify_flown``, a team's separation (``separation``) and the vehicle
    limits (``limits``, the flight's FlightParams: min_height, max_climb, max_dive)."""

    certify_flown = True
    separation = None
    limits = None


class ReplanProblem(_FlownConstraints, Problem):
    """The rest of the route from ``Q`` with heading ``h`` (see the module docstring).

    ``lead`` decodes the decision vector (a :class:`UcavProblem` from ``H``); ``cost`` is the
    cost model of the belief scenario from ``Q``; ``certify_flown`` adds :func:`flown_penalty`.
    """

    def __init__(self, belief: Scenario, heading, lead_distance: float, sample_step: float, name: str = "ucav-replan",
                 certify_flown: bool = True):
        Q = np.asarray(belief.start, dtype=float)
        h = np.asarray(heading, dtype=float)
        h = h / np.linalg.norm(h)
        H = Q + lead_distance * h
        self.start = Q
        self.lead_point = H
        self.lead_distance = float(lead_distance)
        self.certify_flown = bool(certify_flown)
        self.separation = None      # a team's SeparationCheck, set by the flight
        self.limits = None          # the flight's FlightParams (min_height, max_climb, max_dive)
        lead_scenario = Scenario.model_construct(**{**dict(belief), "start": tuple(float(v) for v in H)})
        self.lead = UcavProblem(lead_scenario, sample_step, name=name)
        super().__init__(self.lead.lower, self.lead.upper, name=name,
                         description=f"rest of the route from {tuple(round(v, 2) for v in Q)} with its heading")
        self.scenario = belief
        self.sample_step = float(sample_step)
        self.cost = cost_model(belief)
        self.penalty_factor = float(belief.penalty)
        self.constraint_handling = Penalty()

    @property
    def waypoint_count(self) -> int:
        return self.lead.waypoint_count

    def polylines(self, X: np.ndarray) -> np.ndarray:
        """``(n, D'+3, 3)``: ``Q``, ``H``, the waypoints, ``T`` (``H`` as it is, even below the terrain)."""
        W = self.lead.polylines(X)
        W[:, 0] = self.lead_point
        Q = np.broadcast_to(self.start, (W.shape[0], 1, 3))
        return np.concatenate([Q, W], axis=1)

    def decode(self, x) -> Polyline:
        return Polyline(self.polylines(np.asarray(x, dtype=float).reshape(1, -1))[0])

    def terms(self, X):
        return self.cost.terms(self.polylines(np.atleast_2d(np.asarray(X, dtype=float))), self.sample_step)

    def encode_route(self, points) -> np.ndarray:
        """The decision vector nearest a route ``points (m, 3)`` that runs towards T: each waypoint
        is where the route crosses its plane ``x'_k`` (linear between points; the route's progress
        along ``H'T'`` is made monotone first), clipped to the bounds."""
        lat, z = plane_crossings(self.lead.scenario, points)
        return np.clip(np.concatenate([lat, z]), self.lower, self.upper)

    def raised_seeds(self, x0: np.ndarray, raises: int) -> tuple[np.ndarray, float]:
        """``x0`` and ``raises`` copies with every altitude raised by ``k·dz``, ``dz = (z_max −
        z_min)/16`` of the bounds, ``k = 1 … raises``, clipped to the bounds; and ``dz``."""
        D = self.waypoint_count
        dz = (self.upper[D] - self.lower[D]) / 16.0
        X = np.repeat(np.asarray(x0, dtype=float)[None], raises + 1, axis=0)
        X[:, D:] += (np.arange(raises + 1) * dz)[:, None]
        return np.clip(X, self.lower, self.upper), dz


def plane_crossings(scenario: Scenario, points) -> tuple[np.ndarray, np.ndarray]:
    """Lateral offsets and altitudes where a route ``points (m, 3)`` that runs towards T crosses
    the planes ``x'_k = k·L'/(D+1)`` of ``scenario`` (Section 2.3, from its start): linear between
    points, the route's progress along ``S'T'`` made monotone first; not clipped."""
    P = np.asarray(points, dtype=float)
    c, s = math.cos(scenario.heading), math.sin(scenario.heading)
    dx, dy = P[:, 0] - scenario.start[0], P[:, 1] - scenario.start[1]
    progress = np.maximum.accumulate(c * dx + s * dy)
    lateral = -s * dx + c * dy
    keep = np.concatenate([[True], np.diff(progress) > 1e-12])
    planes = np.arange(1, scenario.waypoints + 1) * (scenario.horizontal_length / (scenario.waypoints + 1))
    lat = np.interp(planes, progress[keep], lateral[keep])
    z = np.interp(planes, progress[keep], P[keep, 2])
    return lat, z


def waypoints_for(scenario: Scenario, remaining_horizontal: float) -> int:
    """``D'``: the scenario's ``D`` scaled by the share of ``L'`` left, at least 1."""
    share = remaining_horizontal / scenario.horizontal_length
    return max(1, math.ceil(scenario.waypoints * share))


class _SeedRowsParams(Params):
    rows: tuple[tuple[float, ...], ...] = Field(description="the positions to start from")
    jitter: float = Field(0.02, ge=0, description="std of the copies, as a share of the box span")
    share: float = Field(0.2, gt=0, le=1, description="share of the population started near the rows")


class SeedRows(Operator):
    """Warm start: replaces the first ``ceil(share·Np)`` rows of ``X`` by ``rows`` (the previous
    plan, re-encoded) and copies of them with Gaussian jitter; the other rows stay fresh.

    Inserted into an algorithm's initialisation after the operator that creates ``X`` and
    before its first :data:`~metaswarm.EVALUATE`, so velocities and every other per-individual
    field of the algorithm are made as usual.
    """

    name = "seed_rows"
    description = "start part of the population at given positions (warm start of a replan)"
    Params = _SeedRowsParams
    provides = ("X",)

    def step(self, state, ctx):
        rows = np.asarray(self.params.rows, dtype=float).reshape(-1, ctx.dimension)
        n = state.X.shape[0]
        k = min(n, max(rows.shape[0], math.ceil(self.params.share * n)))
        seeded = rows[np.arange(k) % rows.shape[0]]
        noise = ctx.rng.normal(0.0, 1.0, seeded.shape) * (self.params.jitter * ctx.span)
        noise[: rows.shape[0]] = 0.0  # the rows themselves, unchanged
        X = state.X.copy()
        X[:k] = np.clip(seeded + noise, ctx.lower, ctx.upper)
        return {"X": X}


def warm_started(optimizer, rows: np.ndarray, *, share: float, jitter: float):
    """``optimizer`` with :class:`SeedRows` before the first EVALUATE of its initialisation."""
    steps = list(optimizer.init.steps)
    first_eval = next(i for i, s in enumerate(steps) if s is EVALUATE)
    seed = SeedRows(rows=tuple(tuple(float(v) for v in r) for r in np.atleast_2d(rows)), share=share, jitter=jitter)
    optimizer.init = Pipeline(*steps[:first_eval], seed, *steps[first_eval:])
    return optimizer
