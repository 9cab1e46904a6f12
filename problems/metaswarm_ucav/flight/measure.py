"""What a flight measures against the true world.

The flown track (samples every ``measure_step`` time units, :class:`~.simulate.Flight`) is
judged piece by piece between consecutive samples, at each piece's midpoint in time and space:

- ``time_inside`` / ``length_inside``: time and (3D) length flown inside an existing zone at
  its *true* position (U3, U10 with the truth's zone motion; accurate to the sampling step);
- ``min_clearance``: the smallest ``z − z_terrain`` over the samples and the chords' ends of
  the flown track between S and T (not S and T themselves), on the scenario's own terrain model
  (Eq. 1 or the height grid);
- ``under_length``: the length of the flown track (the smoothed paths, fillet arcs included)
  below the terrain, certified (:mod:`.clearance`): ``0`` proves no point of the arcs or chords
  lies deeper than the clearance tolerance (U12); ``> 0`` bounds it from above;
  ``below_min_height`` the same for the height ``min_height`` above the terrain;
- ``max_climb`` / ``max_dive``: the steepest climb and dive of the flown chords (longer than
  1e-9), degrees;
- ``flown_length``, ``flight_time``;
- ``replan_ms_median`` / ``_p95`` / ``_max``: wall time per replan (``None`` without replans),
  ``takeoff_ms`` that of the take-off plan (machine-dependent, unlike everything else).

``true_cost`` is Eq. (2) of the flown track against the true world: ``C_length``,
``C_altitude``, ``C_power`` and ``C_collision`` are the cost model's (``CostModel.terms``) of the
track as a polyline from S to T, with ``C_collision`` from ``under_length``; ``C_danger = min(1, length_inside / Σ 2r)`` (Eq. 5) over every
true zone (pop-ups included); ``C_smoothing`` (Eq. 13) counts the connections whose fillet the
UCAV completed (the track's own samples are not connections).
"""

from __future__ import annotations

import numpy as np

from ..cost import cost_model
from .clearance import certified_under
from .simulate import Flight

#: Keys of :func:`flight_metrics`, in output order.
METRIC_KEYS = ("time_inside", "length_inside", "min_clearance", "under_length", "below_min_height", "max_climb",
               "max_dive", "flown_length", "flight_time",
               "true_cost", "feasible", "plans", "replans", "rejected", "evaluations", "replan_ms_median", "replan_ms_p95", "replan_ms_max", "takeoff_ms")


def flight_metrics(flight: Flight) -> dict:
    """The measured quantities of a flight (keys :data:`METRIC_KEYS`), as plain numbers."""
    sc = flight.scenario
    t, P = flight.times, flight.points
    dt = np.diff(t)
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    mid_t = 0.5 * (t[1:] + t[:-1])
    mid_xy = 0.5 * (P[1:, :2] + P[:-1, :2])
    inside = flight.world.inside(mid_t, mid_xy)
    length_inside = float(seg[inside].sum())
    terrain = sc.terrain_model
    clearance = np.concatenate([terrain.clearance(P), terrain.clearance(flight.route)])
    ends = [0, P.shape[0] - 1, P.shape[0], clearance.size - 1]
    clearance[ends] = np.inf   # S and T lie on the terrain when raised to it (U2): the track between them counts
    under = float(certified_under(terrain, flight.route[None], flight.sagitta[None], flight.params.sample_step,
                                  sc.terrain.clearance_tolerance)[0])
    low = under if flight.params.min_height == 0 else float(certified_under(
        terrain, flight.route[None], flight.sagitta[None], flight.params.sample_step, sc.terrain.clearance_tolerance,
        height=flight.params.min_height)[0])
    D = np.diff(flight.route, axis=0)
    gamma = np.degrees(np.arctan2(D[:, 2], np.hypot(D[:, 0], D[:, 1])))
    gamma[np.linalg.norm(D, axis=1) <= 1e-9] = 0.0     # (coinciding points: no angle)

    bare = sc.with_overrides(zones=())
    terms = cost_model(bare).terms(P[None], flight.params.sample_step)
    diameters = float(2 * flight.world.radius.sum())
    danger = min(1.0, length_inside / diameters) if diameters > 0 else 0.0
    bad, total = flight.flown_fillets
    smoothing = sc.penalty + bad / max(total, 1) if bad else 0.0
    L = float(terms.L_traj[0])
    collision = sc.penalty + under / L if under > 0 else 0.0
    true_cost = float(terms.length[0] + terms.altitude[0] + terms.power[0]) + collision + danger + smoothing

    wall = np.array([p.wall_ms for p in flight.attempts[1:]])   # replans only, not the take-off plan
    return {
        "time_inside": float(dt[inside].sum()),
        "length_inside": length_inside,
        "min_clearance": float(clearance.min()),
        "under_length": under,
        "below_min_height": low,
        "max_climb": float(gamma.max(initial=0.0)),
        "max_dive": float(-gamma.min(initial=0.0)),
        "flown_length": float(seg.sum()),
        "flight_time": flight.duration,
        "true_cost": true_cost,
        "feasible": bool(terms.L_nf[0] == 0 and under == 0 and bad == 0),
        "plans": len(flight.plans),
        "replans": len(flight.plans) - 1,
        "rejected": sum(not p.adopted for p in flight.attempts),
        "evaluations": int(sum(p.evaluations for p in flight.attempts)),
        "replan_ms_median": float(np.median(wall)) if wall.size else None,
        "replan_ms_p95": float(np.percentile(wall, 95)) if wall.size else None,
        "replan_ms_max": float(wall.max()) if wall.size else None,
        "takeoff_ms": float(flight.plans[0].wall_ms),
    }
