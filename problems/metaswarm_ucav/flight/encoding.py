"""The spherical-vector encoding of a flight's plans (``encoding = "spherical"``).

The SPSO benchmark's representation (Phung & Ha 2021; ``docs/spso.md``,
:func:`metaswarm_spso.benchmark.spherical_nodes`) on the problem of a plan: the decision vector
is ``[r_1 … r_D, ψ_1 … ψ_D, φ_1 … φ_D]``, one ``(magnitude, elevation, azimuth)`` per segment,
and waypoint ``w_k`` is reached from ``w_{k−1}`` (``w_0`` the plan's origin: S at take-off, the
lead point ``H`` of a replan) by ``x += r cosψ sinφ``, ``y += r cosψ cosφ``, ``z += r sinψ``,
each coordinate clipped after each step to the map rectangle and the altitude limits
``[Z_min, Z_max]`` (U1, U7). The route is then ``S, w_1 … w_D, T`` (``Q, H, w_1 … w_D', T`` for a
replan) with the ``D`` (``D'``) of the Cartesian encoding, and everything else of the flight (its
cost, the flown constraints, the adoption, the smoothing) reads those waypoints.

**Bounds** (:class:`SphericalBounds`, the benchmark's by default): ``r ∈ [0, 2·|w_0 T|/D]``,
``ψ ∈ [−π/4, π/4]``, ``φ ∈ [φ_0 − π/4, φ_0 + π/4]`` with ``φ_0 = atan2(dx, dy)`` of ``w_0 → T``,
which with the ``sin``/``cos`` order above puts T's direction in the middle of the range (the
``heading = "target"`` reading of S3; their own ``atan2(dy, dx)`` would tilt it by ``90° − 2φ_0``,
which on a flight's changing headings can leave T outside the range).

A warm start re-encodes the rest of the current route in the same encoding
(:meth:`SphericalPlanProblem.encode_route`): the waypoints where the route crosses the planes
``x'_k`` of Section 2.3 (the Cartesian encoding's warm start), as steps from ``w_0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from metaswarm import Problem
from metaswarm.constraints import Penalty

from ..cost import check_path_samples, cost_model
from ..problem import Polyline
from ..scenario import Scenario
from .replan import _FlownConstraints, belief_scenario, lead_distance, plane_crossings, waypoints_for

@dataclass(frozen=True)
class SphericalBounds:
    """The box of the spherical vector: ``r ∈ [0, magnitude_factor·|w_0 T|/D]``, ``|ψ| ≤
    elevation_max``, ``|φ − φ_0| ≤ azimuth_half_width`` (radians; the SPSO benchmark's values)."""

    magnitude_factor: float = 2.0
    elevation_max: float = math.pi / 4
    azimuth_half_width: float = math.pi / 4

    def box(self, origin, target, segments: int) -> tuple[np.ndarray, np.ndarray]:
        origin, target = np.asarray(origin, dtype=float), np.asarray(target, dtype=float)
        d = target - origin
        phi0 = math.atan2(d[0], d[1])
        r_max = self.magnitude_factor * float(np.linalg.norm(d)) / segments
        n = segments
        lower = np.concatenate([np.zeros(n), np.full(n, -self.elevation_max), np.full(n, phi0 - self.azimuth_half_width)])
        upper = np.concatenate([np.full(n, r_max), np.full(n, self.elevation_max), np.full(n, phi0 + self.azimuth_half_width)])
        return lower, upper


class SphericalPlanProblem(_FlownConstraints, Problem):
    """A plan's problem in the spherical encoding (module docstring): the take-off plan from S
    (``heading = None``) or a replan from ``Q`` with its heading and lead ``ℓ``; the cost, the
    constraints and the penalised total are those of the Cartesian plan problems
    (:class:`~.replan.FlownUcavProblem`, :class:`~.replan.ReplanProblem`) on the decoded route."""

    def __init__(self, belief: Scenario, sample_step: float, *, heading=None, lead_distance: float | None = None,
                 name: str = "ucav-plan", certify_flown: bool = True, bounds: SphericalBounds = SphericalBounds()):
        Q = np.asarray(belief.start, dtype=float)
        if heading is None:
            prefix, self.lead_distance = Q[None], None
        else:
            h = np.asarray(heading, dtype=float)
            H = Q + float(lead_distance) * h / np.linalg.norm(h)
            prefix, self.lead_distance = np.stack([Q, H]), float(lead_distance)
        self.start, self.origin, self._prefix = Q, prefix[-1], prefix
        self.lead_point = None if heading is None else prefix[-1]
        self.target = np.asarray(belief.target_point, dtype=float)
        D = int(belief.waypoints)
        self._segments = D
        self.bounds = bounds
        lower, upper = bounds.box(self.origin, self.target, D)
        super().__init__(lower, upper, name=name,
                         description=f"{'rest of the route' if heading is not None else 'UCAV plan'} from "
                                     f"{tuple(round(v, 2) for v in Q)}, spherical vector, D = {D}")
        terrain = belief.terrain
        z_min, z_max = belief.z_limits
        self.map_lower = np.array([terrain.x_range[0], terrain.y_range[0], z_min])
        self.map_upper = np.array([terrain.x_range[1], terrain.y_range[1], z_max])
        longest = float(np.linalg.norm(self.map_upper - self.map_lower)) + float(np.linalg.norm(self.target - self.origin))
        check_path_samples(belief.terrain_model, longest, D + 2, sample_step,
                           f"map and altitudes {self.map_lower.tolist()} to {self.map_upper.tolist()}")
        self.scenario = belief
        self.sample_step = float(sample_step)
        self.certify_flown = bool(certify_flown)
        self.separation = None      # a team's SeparationCheck, set by the flight
        self.limits = None          # the flight's FlightParams (min_height, max_climb, max_dive)
        self.cost = cost_model(belief)
        self.penalty_factor = float(belief.penalty)
        self.constraint_handling = Penalty()

    @property
    def waypoint_count(self) -> int:
        return self._segments

    def waypoints(self, X: np.ndarray) -> np.ndarray:
        """``(n, D, 3)``: the decoded waypoints of a batch ``X (n, 3D)``."""
        from metaswarm_spso.benchmark import spherical_nodes

        return spherical_nodes(np.atleast_2d(np.asarray(X, dtype=float)), self.origin, self.map_lower, self.map_upper)

    def polylines(self, X: np.ndarray) -> np.ndarray:
        """``(n, p, 3)``: S (or ``Q, H``), the decoded waypoints, T."""
        Wp = self.waypoints(X)
        n = Wp.shape[0]
        return np.concatenate([np.broadcast_to(self._prefix, (n,) + self._prefix.shape), Wp,
                               np.broadcast_to(self.target, (n, 1, 3))], axis=1)

    def decode(self, x) -> Polyline:
        return Polyline(self.polylines(np.asarray(x, dtype=float).reshape(1, -1))[0])

    def encode(self, waypoints) -> np.ndarray:
        """The spherical vector of ``D`` waypoints ``(D, 3)`` reached in turn from the origin
        (:func:`metaswarm_spso.benchmark.spherical_vector`; clipped to the bounds)."""
        from metaswarm_spso.benchmark import spherical_vector

        W = np.asarray(waypoints, dtype=float)
        if W.shape != (self._segments, 3):
            raise ValueError(f"expected {self._segments} waypoints, got shape {W.shape}")
        return spherical_vector(W, self.origin, self.lower, self.upper)

    def terms(self, X):
        return self.cost.terms(self.polylines(np.atleast_2d(np.asarray(X, dtype=float))), self.sample_step)

    def _plane_waypoints(self, points) -> np.ndarray:
        """Where a route crosses the planes ``x'_k`` of ``w_0 → T``, as 3D points ``(D, 3)``."""
        frame = Scenario.model_construct(**{**dict(self.scenario), "start": tuple(float(v) for v in self.origin)})
        lat, z = plane_crossings(frame, points)
        along = np.arange(1, self._segments + 1) * (frame.horizontal_length / (self._segments + 1))
        c, s = math.cos(frame.heading), math.sin(frame.heading)
        return np.stack([self.origin[0] + along * c - lat * s, self.origin[1] + along * s + lat * c, z], axis=1)

    def encode_route(self, points) -> np.ndarray:
        """The spherical vector of the route ``points (m, 3)``: its crossings of the planes
        ``x'_k`` (module docstring), encoded from the origin and clipped to the bounds."""
        return self.encode(self._plane_waypoints(points))

    def raised_seeds(self, x0: np.ndarray, raises: int) -> tuple[np.ndarray, float]:
        """``x0`` and ``raises`` copies whose decoded waypoints are raised by ``k·dz``, ``dz =
        (Z_max − Z_min)/16``, ``k = 1 … raises`` (clipped to the altitude limits), re-encoded; and ``dz``."""
        dz = (self.map_upper[2] - self.map_lower[2]) / 16.0
        W = self.waypoints(x0)[0]
        rows = [x0]
        for k in range(1, raises + 1):
            raised = W.copy()
            raised[:, 2] = np.clip(raised[:, 2] + k * dz, self.map_lower[2], self.map_upper[2])
            rows.append(self.encode(raised))
        return np.array(rows, dtype=float), dz


def spherical_plan_problem(scenario: Scenario, zones, start, heading, flown: float, params, separation=None):
    """The plan problem of :func:`~.simulate.plan_problem` in the spherical encoding: from S
    with ``D`` waypoints at take-off (``heading`` ``None``), else from ``Q`` with the lead and the
    ``D'`` of a replan; zones as believed, the range left after ``flown``."""
    start = np.asarray(start, dtype=float)
    T = scenario.target_point
    if heading is None:
        belief = belief_scenario(scenario, start, zones, scenario.max_length - flown, scenario.waypoints)
        problem = SphericalPlanProblem(belief, params.sample_step, name=f"ucav-{scenario.name}",
                                       certify_flown=params.certify_flown)
    else:
        D = waypoints_for(scenario, math.hypot(T[0] - start[0], T[1] - start[1]))
        belief = belief_scenario(scenario, start, zones, scenario.max_length - flown, D)
        ell = lead_distance(scenario, start, heading, params.lead_for(scenario.ucav.min_turn_radius),
                            params.lead_halvings, params.sample_step)
        problem = SphericalPlanProblem(belief, params.sample_step, heading=heading, lead_distance=ell,
                                       name=f"ucav-{scenario.name}-replan", certify_flown=params.certify_flown)
    problem.separation, problem.limits = separation, params
    return problem
