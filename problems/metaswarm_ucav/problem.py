"""The decision vector of Section 2.3 and the UCAV :class:`~metaswarm.Problem`.

``x = [y'_1 … y'_D, z_1 … z_D]`` (U8): waypoint ``k`` lies on the vertical plane at
``x'_k = k·L'/(D+1)`` along ``S'T'``, at lateral offset ``y'_k`` and absolute altitude ``z_k``.
World coordinates are the inverse of Eq. (15):

    x = x_S + x'·cos θ − y'·sin θ,    y = y_S + x'·sin θ + y'·cos θ.

Bounds: ``y'_k ∈ [−lateral_range, lateral_range]`` (U9), ``z_k ∈ [Z_min, Z_max]`` (U7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from metaswarm import Problem
from metaswarm.constraints import Evaluation, Penalty

from .cost import DEFAULT_SAMPLE_STEP, CostTerms, _kernel, check_path_samples, cost_model
from .scenario import Scenario
from .smoothing import SmoothedPath, fillet_radii, smooth_path


@dataclass(frozen=True)
class Polyline:
    """A path from S to T: ``waypoints (p, 3)``, S first and T last."""

    waypoints: np.ndarray

    @property
    def interior(self) -> np.ndarray:
        return self.waypoints[1:-1]

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def fillet_radii(self) -> np.ndarray:
        """``R_i`` of Eq. (32) at each interior waypoint."""
        return fillet_radii(self.waypoints)

    def smooth(self, scenario: Scenario, spacing: float = 0.5) -> SmoothedPath:
        """The smoothed path (Section 5), sampled every ``spacing`` map units or so."""
        return smooth_path(self.waypoints, min_turn_radius=scenario.ucav.min_turn_radius,
                           speed=scenario.ucav.speed, spacing=spacing)


class UcavProblem(Problem):
    """Minimise the cost of Eq. (2) over the ``2D`` variables of Section 2.3 (U8, U9).

    A constrained problem (spec C4): :meth:`evaluate` returns the objective
    ``C_length + C_altitude + C_danger`` with three inequality constraints, the power
    ``L_nf/L_traj`` (U6), the certified collision ``L_under/L_traj`` (U12) and the smoothing
    ``N_impossible/N_total`` (U11). Its default constraint handling is the ``penalty`` method in the
    ``"constraint"`` form with ``P`` = the scenario's penalty (5): every run ranks by the paper's
    ``F`` of Eq. (2), bit for bit (:meth:`penalised_cost`); ``--constraint-handling`` picks another.
    """

    n_ieq = 3
    penalty_form = "constraint"

    def __init__(self, scenario: Scenario, sample_step: float = DEFAULT_SAMPLE_STEP, *, name: str | None = None):
        D = scenario.waypoints
        z_min, z_max = scenario.z_limits
        lat = scenario.lateral_range
        super().__init__(
            np.concatenate([np.full(D, -lat), np.full(D, z_min)]),
            np.concatenate([np.full(D, lat), np.full(D, z_max)]),
            name=name or f"ucav-{scenario.name}",
            description=f"UCAV 3D path planning, scenario {scenario.name} ({len(scenario.zones)} zones, D = {D})",
        )
        self.scenario = scenario
        self.sample_step = float(sample_step)
        self.cost = cost_model(scenario)
        self.penalty_factor = float(scenario.penalty)
        self.constraint_handling = Penalty()
        zs = (z_min, z_max, scenario.start_point[2], scenario.target_point[2])
        longest = math.hypot(scenario.horizontal_length / (D + 1), 2 * lat, max(zs) - min(zs))
        check_path_samples(scenario.terrain_model, longest, D + 1, self.sample_step,
                           f"lateral range ±{lat:g}, altitudes {min(zs):g} to {max(zs):g}")
        self._along = np.arange(1, D + 1) * (scenario.horizontal_length / (D + 1))   # x'_k
        self._cos, self._sin = math.cos(scenario.heading), math.sin(scenario.heading)

    @property
    def waypoint_count(self) -> int:
        """``D``."""
        return self.scenario.waypoints

    # ------------------------------------------------------------------ encoding
    def polylines(self, X: np.ndarray) -> np.ndarray:
        """Decode a batch ``X (n, 2D)`` into polylines ``(n, D+2, 3)`` (inverse of Eq. 15), in one
        compiled pass (:func:`.cost_kernel.decode_polylines`, the bits of :meth:`polylines_numpy`)."""
        X = np.asarray(X, dtype=float)
        if X.ndim == 2 and X.shape[1] == 2 * self.waypoint_count:
            return _kernel("cost_kernel").decode_polylines(X, self._along, self._cos, self._sin, self.cost.start,
                                                           self.cost.target)
        return self.polylines_numpy(X)

    def polylines_numpy(self, X: np.ndarray) -> np.ndarray:
        """:meth:`polylines` in numpy: ``x = x_S + x'_k cos θ − y'_k sin θ``,
        ``y = y_S + x'_k sin θ + y'_k cos θ``, ``z = z_k``, S first and T last."""
        X = np.asarray(X, dtype=float)
        n, D = X.shape[0], self.waypoint_count
        lateral, z = X[:, :D], X[:, D:]
        S = self.cost.start
        W = np.empty((n, D + 2, 3))
        W[:, 0] = S
        W[:, -1] = self.cost.target
        W[:, 1:-1, 0] = S[0] + self._along * self._cos - lateral * self._sin
        W[:, 1:-1, 1] = S[1] + self._along * self._sin + lateral * self._cos
        W[:, 1:-1, 2] = z
        return W

    def decode(self, x) -> Polyline:
        """The path of one decision vector."""
        return Polyline(self.polylines(np.asarray(x, dtype=float).reshape(1, -1))[0])

    def encode(self, waypoints) -> np.ndarray:
        """Eq. (15): the decision vector of interior waypoints ``(D, 3)`` (or a full polyline
        ``(D+2, 3)``) lying on the planes ``x'_k``; raises ``ValueError`` if they do not."""
        W = np.asarray(waypoints, dtype=float)
        D = self.waypoint_count
        if W.shape == (D + 2, 3):
            W = W[1:-1]
        if W.shape != (D, 3):
            raise ValueError(f"expected {D} interior waypoints (or {D + 2} with S and T), got shape {W.shape}")
        dx, dy = W[:, 0] - self.cost.start[0], W[:, 1] - self.cost.start[1]
        along = self._cos * dx + self._sin * dy
        lateral = -self._sin * dx + self._cos * dy
        if not np.allclose(along, self._along, rtol=0, atol=1e-9 * max(1.0, self.scenario.horizontal_length)):
            raise ValueError("the waypoints do not lie on the planes x'_k = k·L'/(D+1) of Section 2.3")
        return np.concatenate([lateral, W[:, 2]])

    # ------------------------------------------------------------------ cost
    def evaluate(self, X: np.ndarray) -> Evaluation:
        """The constrained form of Eq. (2) (spec C4): costs ``C_length + C_altitude + C_danger`` and
        the three constraint values :data:`~.cost.CONSTRAINT_KEYS` of each row of ``X``."""
        objective, G = self.cost.constrained(self.polylines(X), self.sample_step)
        return Evaluation(objective, G)

    def penalised_cost(self, evaluation: Evaluation) -> np.ndarray:
        """``F`` of Eq. (2), the paper's penalty cost, of an :class:`~metaswarm.constraints.Evaluation`
        this problem returned: what the default ``penalty`` method ranks by (C4)."""
        return self.cost.penalised(evaluation.costs, evaluation.ineq)

    def total(self, X) -> np.ndarray:
        """``F`` of Eq. (2) of each row of ``X`` (``penalised_cost(evaluate(X))``)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return self.cost.total(self.polylines(X), self.sample_step)

    def terms(self, X, sample_step: float | None = None) -> CostTerms:
        """Every cost term of each row of ``X`` (or of one vector ``x``)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return self.cost.terms(self.polylines(X), self.sample_step if sample_step is None else float(sample_step))
