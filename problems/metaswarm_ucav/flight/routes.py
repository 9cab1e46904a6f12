"""Routes as flown, and how a flight judges them (:mod:`.simulate`).

A route is the chords of a smoothed path (Section 5) with their sagittas (:mod:`.clearance`):
the rest of a plan from where the UCAV is (:func:`route_ahead`), or a plan up to where it was
left (:func:`route_until`); the flown track of a flight's plans, sampled (:func:`_track`) and as
chords (:func:`_flown_route`). :func:`judge_route` gives a route the ``(objective, violation)`` pair
by which a flight compares a replan with the current route under its constraint method.
"""

from __future__ import annotations

import math

import numpy as np

from ..cost import cost_model
from ..scenario import Scenario, Zone
from ..smoothing import SmoothedPath
from .clearance import certified_under
from .params import FlightParams
from .replan import belief_scenario, climb_violation


def _position(sm: SmoothedPath, d: float) -> tuple[np.ndarray, np.ndarray]:
    """Point at distance ``d`` along a smoothed path, and the unit direction of flight there."""
    d = min(max(d, 0.0), sm.length)
    pos = np.array([np.interp(d, sm.distance, sm.points[:, c]) for c in range(3)])
    i = int(np.clip(np.searchsorted(sm.distance, d, side="right"), 1, sm.points.shape[0] - 1))
    step = sm.points[i] - sm.points[i - 1]
    norm = float(np.linalg.norm(step))
    return pos, (step / norm if norm > 0 else step)


def route_ahead(sm: SmoothedPath, d: float, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rest of a smoothed path from distance ``d`` (at ``pos``) as chords, with their sagittas."""
    i0 = int(np.searchsorted(sm.distance, d, side="right"))
    return np.concatenate([pos[None], sm.points[i0:]]), sm.sagitta[max(i0 - 1, 0):]


def route_until(sm: SmoothedPath, d: float) -> tuple[np.ndarray, np.ndarray]:
    """A smoothed path from its start to distance ``d`` as chords, with their sagittas."""
    d = min(max(d, 0.0), sm.length)
    i = max(int(np.searchsorted(sm.distance, d, side="left")), 1)
    pos, _ = _position(sm, d)
    return np.concatenate([sm.points[:i], pos[None]]), sm.sagitta[:i]


def judge_route(scenario: Scenario, zones: list[Zone], Q, flown: float, points: np.ndarray, sagitta: np.ndarray,
                fillets: tuple[int, int], params: FlightParams, at_start: bool = False,
                separation=None) -> tuple[float, float]:
    """``(objective, violation)`` of a route as flown from ``Q`` (chords with sagittas, and its
    ``(impossible, total)`` fillets still to fly): the objective and violation of
    :func:`~.replan.verdicts` on the chords, against ``zones`` on a clock from now, ``L_under``
    certified on the chords' envelope (:mod:`.clearance`) and ``N_impossible`` that of the fillets;
    a team's separation shortfall added to the violation."""
    belief = belief_scenario(scenario, Q, zones, scenario.max_length - flown, 1)
    cost = cost_model(belief)
    W = points[None]
    terms = cost.terms(W, params.sample_step)
    under = certified_under(scenario.terrain_model, W, sagitta[None], params.sample_step,
                            scenario.terrain.clearance_tolerance, exclude_start=at_start, height=params.min_height)[0]
    L = float(terms.L_traj[0])
    f = float(terms.length[0] + terms.altitude[0] + terms.danger[0])
    bad, total = fillets
    v = (under + float(terms.L_nf[0])) / L + bad / max(total, 1)
    if separation is not None:
        v += float(separation.shortfall_of_route(points)[0])
    v += float(climb_violation(W, params.max_climb, params.max_dive)[0])
    return f, float(v)


def _fillets_ahead(sm: SmoothedPath, d: float) -> tuple[int, int]:
    """``(impossible, total)`` of the fillets of ``sm`` whose exit lies beyond distance ``d``."""
    bad = total = 0
    for f in sm.fillets:
        idx = int(np.argmin(np.linalg.norm(sm.points - f.exit, axis=1)))
        if sm.distance[idx] > d:
            total += 1
            bad += not f.possible
    return bad, total


def _decision(adopt: bool, new: tuple[float, float], cur: tuple[float, float], method: str) -> str:
    """Why a replan was adopted or not, in words."""
    (fn, vn), (fc, vc) = new, cur
    verb = "adopted" if adopt else "kept the current route"
    if vn <= 0 and vc <= 0:
        return f"{verb}: both feasible, objective {fn:.4f} vs {fc:.4f} ({method})"
    return f"{verb}: violation {vn:.4g} vs {vc:.4g} of the current route, objective {fn:.4f} vs {fc:.4f} ({method})"


def _flown_route(plans: list, switch: list[float], arrived: float, speed: float):
    """The flown track as chords of the plans' smoothed paths, with their sagittas."""
    ends = switch[1:] + [arrived]
    pts, sag = [], []
    for plan, end in zip(plans, ends):
        P, s = route_until(plan.smoothed, speed * (end - plan.time))
        pts.append(P if not pts else P[1:])
        sag.append(s)
    return np.concatenate(pts), np.concatenate(sag)


def _track(plans: list, switch: list[float], arrived: float, speed: float, step: float):
    """Track samples every ``step`` time units (and at every switch and the arrival)."""
    n = int(math.floor(arrived / step))
    times = np.unique(np.concatenate([np.arange(n + 1) * step, switch, [arrived]]))
    times = times[times <= arrived]
    plan_of = np.searchsorted(np.asarray(switch), times, side="right") - 1
    points = np.empty((times.size, 3))
    for k, plan in enumerate(plans):
        sel = plan_of == k
        d = np.clip(speed * (times[sel] - plan.time), 0.0, plan.smoothed.length)
        points[sel] = np.stack([np.interp(d, plan.smoothed.distance, plan.smoothed.points[:, c]) for c in range(3)], axis=1)
    points[-1] = plans[-1].smoothed.points[-1]
    return times, points, plan_of


def _flown_fillets(plans: list, switch: list[float], arrived: float, speed: float) -> tuple[int, int]:
    """``(impossible, total)`` over the connections whose fillet the UCAV completed on its plan."""
    ends = switch[1:] + [arrived]
    bad = total = 0
    for plan, end in zip(plans, ends):
        reach = speed * (end - plan.time) + 1e-9
        for f in plan.smoothed.fillets:
            idx = int(np.argmin(np.linalg.norm(plan.smoothed.points - f.exit, axis=1)))
            if plan.smoothed.distance[idx] <= reach:
                total += 1
                bad += not f.possible
    return bad, total
