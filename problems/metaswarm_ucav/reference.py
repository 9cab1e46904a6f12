"""A straightforward one-path-at-a-time evaluation of the cost of Eq. (2).

It follows the spec line by line, with Python loops over segments, zones and connections
(numpy only for the samples of one segment), and serves as the independent check of the
vectorised :mod:`.cost` in the tests and as the baseline of ``benchmarks/bench_ucav.py``.
The fillet test uses Eq. (32) as written (``arccos``, ``tan``); the exact ``L_inside`` solves
the same quadratic with scalar arithmetic; ``L_under`` samples the same pieces with the
double-precision terrain.
"""

from __future__ import annotations

import math

import numpy as np

from .scenario import Scenario


def path_cost(scenario: Scenario, waypoints, sample_step: float = 0.5) -> dict:
    """The terms of one polyline ``(p, 3)`` from S to T (S and T as raised by U2), with
    ``L_under`` by plain sampling at ``sample_step`` (no certification: the independent re-check
    of the certified cost, U12)."""
    W = np.asarray(waypoints, dtype=float)
    terrain = scenario.terrain_model
    speed = scenario.ucav.speed
    P = scenario.penalty
    z_min, z_max = scenario.z_limits

    L_traj = altitude_integral = L_inside = L_under = 0.0
    lengths = []
    for j in range(W.shape[0] - 1):
        A, B = W[j], W[j + 1]
        L = math.dist(A, B)
        t0 = L_traj / speed
        lengths.append(L)
        altitude_integral += L * (A[2] + B[2]) / 2
        L_inside += _inside_on_segment(scenario, A, B, L, t0)
        L_under += _under_on_segment(A, B, L, sample_step, terrain, scenario.terrain.clearance_tolerance,
                                     first=(j == 0), last=(j == W.shape[0] - 2))
        L_traj += L

    n_total = W.shape[0] - 2
    n_impossible = 0
    for i in range(1, W.shape[0] - 1):
        if not _connection_possible(W[i - 1], W[i], W[i + 1], scenario.ucav.min_turn_radius):
            n_impossible += 1

    A_traj = altitude_integral / L_traj
    c_length = max(0.0, 1 - scenario.straight_length / L_traj)
    c_altitude = (A_traj - z_min) / (z_max - z_min)
    diameters = sum(2 * z.radius for z in scenario.zones)
    c_danger = min(1.0, L_inside / diameters) if diameters > 0 else 0.0
    L_nf = max(0.0, L_traj - scenario.max_length)
    c_power = P + L_nf / L_traj if L_nf > 0 else 0.0
    c_collision = P + L_under / L_traj if L_under > 0 else 0.0
    c_smoothing = P + n_impossible / n_total if n_impossible > 0 else 0.0
    total = c_length + c_altitude + c_danger + c_power + c_collision + c_smoothing
    return {
        "length": c_length, "altitude": c_altitude, "danger": c_danger, "power": c_power,
        "collision": c_collision, "smoothing": c_smoothing, "total": total,
        "L_traj": L_traj, "L_ST": scenario.straight_length, "A_traj": A_traj, "L_inside": L_inside,
        "L_under": L_under, "L_nf": L_nf, "N_impossible": n_impossible, "N_total": n_total,
        "feasible": L_nf == 0 and L_under == 0 and n_impossible == 0,
    }


def _inside_on_segment(scenario: Scenario, A, B, L, t0) -> float:
    """Length of the segment inside at least one zone (exact, union over zones)."""
    if L == 0:
        return 0.0
    speed = scenario.ucav.speed
    intervals = []
    for zone in scenario.zones:
        (X, Y), (vx, vy), r = zone.center, zone.velocity, zone.radius
        # relative horizontal position p + u·s for arc length s in [0, L]
        px = A[0] - X - vx * t0
        py = A[1] - Y - vy * t0
        ux = (B[0] - A[0]) / L - vx / speed
        uy = (B[1] - A[1]) / L - vy / speed
        qa = ux * ux + uy * uy
        qb = px * ux + py * uy
        qc = px * px + py * py - r * r
        if qa == 0:
            if qc < 0:
                intervals.append((0.0, L))
            continue
        disc = qb * qb - qa * qc
        if disc <= 0:
            continue
        s1 = (-qb - math.sqrt(disc)) / qa
        s2 = (-qb + math.sqrt(disc)) / qa
        lo, hi = max(s1, 0.0), min(s2, L)
        if hi > lo:
            intervals.append((lo, hi))
    total, reach = 0.0, 0.0
    for lo, hi in sorted(intervals):
        if hi > reach:
            total += hi - max(lo, reach)
            reach = hi
    return total


def _under_on_segment(A, B, L, step, terrain, tolerance, *, first: bool, last: bool) -> float:
    """Sampled length below the terrain: ``ceil(L/step)`` pieces; on each, the share of its
    length where the clearance, linear between the two ends, is negative. A clearance in
    ``[−tolerance, 0)`` counts as touching, 0 (U12)."""
    n = max(1, math.ceil(L / step))
    s = np.arange(n + 1) / n
    pts = A + s[:, None] * (B - A)
    g = pts[:, 2] - terrain.height(pts[:, 0], pts[:, 1])
    g[(g < 0) & (g >= -tolerance)] = 0.0
    if first:
        g[0] = max(g[0], 0.0)
    if last:
        g[-1] = max(g[-1], 0.0)
    g0, g1 = g[:-1], g[1:]
    with np.errstate(invalid="ignore", divide="ignore"):
        share = (np.maximum(-g0, 0) + np.maximum(-g1, 0)) / (np.abs(g0) + np.abs(g1))
    share[(g0 >= 0) & (g1 >= 0)] = 0.0     # on or above the terrain at both ends
    return float(L / n * share.sum())


def _connection_possible(w0, w1, w2, min_radius) -> bool:
    """Eq. (32): the largest fillet at ``w1`` must have radius ``>= min_radius`` (U11)."""
    L1, L2 = math.dist(w0, w1), math.dist(w1, w2)
    if L1 == 0 or L2 == 0:
        return False
    q1 = (w1 - w0) / L1
    q2 = (w2 - w1) / L2
    beta = math.acos(max(-1.0, min(1.0, -float(q2 @ q1))))
    if beta == math.pi:
        return True
    return 0.5 * min(L1, L2) * math.tan(beta / 2) >= min_radius
