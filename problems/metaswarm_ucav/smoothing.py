"""Path smoothing by circular fillets, Section 5, Eqs. (30)–(33).

At interior waypoint ``w_i`` between segments ``w_{i-1}→w_i`` (length ``L_i``, direction
``q_i``, Eq. 30) and ``w_i→w_{i+1}`` (``L_{i+1}``, ``q_{i+1}``, Eq. 31), the angle of the
connection is ``β_i = arccos(−q_{i+1}·q_i)`` (``β = π`` on a straight line). The largest fillet
that fits has radius (Eq. 32)

    R_i = 0.5 · min(L_i, L_{i+1}) · tan(β_i / 2)

and its center lies on the bisector (Eq. 33): ``C_i = w_i + (R_i / sin(β_i/2)) ·
(q_{i+1} − q_i) / ‖q_{i+1} − q_i‖``. The arc touches the two segments at ``A = w_i − τ q_i`` and
``B = w_i + τ q_{i+1}`` with ``τ = R_i / tan(β_i/2) = 0.5·min(L_i, L_{i+1})``, so neighbouring
fillets never overlap.

:func:`connections_possible` is the per-connection feasibility used by the cost (a batch,
vectorised); :func:`smooth_path` builds the smoothed path of one polyline for output and plots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def connections_possible(d_in: np.ndarray, L_in: np.ndarray, d_out: np.ndarray, L_out: np.ndarray,
                         min_radius: float) -> np.ndarray:
    """Whether each connection can be smoothed: ``R_i >= min_radius`` (Eq. 32, spec C_smoothing).

    ``d_in``, ``d_out`` are the segment vectors before and after the waypoint (shape ``(..., 3)``),
    ``L_in``, ``L_out`` their lengths. With ``c = cos β = −d_in·d_out / (L_in L_out)`` and
    ``tan²(β/2) = (1 − c)/(1 + c)``, the test ``0.5·m·tan(β/2) >= R_min`` (``m = min(L_in, L_out)``)
    is evaluated without division as ``m/2 · √(L_in L_out + d_in·d_out) >= R_min · √(L_in L_out −
    d_in·d_out)`` (square roots rather than squares, which underflow for radii below 1e-154 and
    would let a path that turns back on itself pass). A straight connection (``β = π``) passes
    for every ``m > 0``; a connection next to a zero-length segment is impossible (U11).
    """
    dot = np.einsum("...c,...c->...", d_in, d_out)
    LL = L_in * L_out
    m = np.minimum(L_in, L_out)
    sin_half = np.sqrt(np.maximum(LL + dot, 0.0))  # √(2 LL)·sin(β/2): 0 where the path turns back
    cos_half = np.sqrt(np.maximum(LL - dot, 0.0))  # √(2 LL)·cos(β/2): 0 where it goes straight on
    return (m > 0) & (0.5 * m * sin_half >= min_radius * cos_half)


def vector_lengths(d: np.ndarray) -> np.ndarray:
    """Euclidean lengths of the vectors ``d (..., 3)``: ``np.linalg.norm`` where no square can
    underflow or overflow, and scaled by the largest component where one could (a component below
    ``1e-150`` or above ``1e150`` in size): ``np.linalg.norm`` gives ``2.2e-162`` for
    ``(0, 0, 1.98e-162)``, and the unit vector ``d / L`` of length 0.89 would turn a straight
    connection into an arc of NaN points."""
    d = np.asarray(d, dtype=float)
    L = np.linalg.norm(d, axis=-1)
    scale = np.max(np.abs(d), axis=-1)
    extreme = (scale > 0) & ((scale < 1e-150) | (scale > 1e150)) & np.isfinite(scale)
    if extreme.any():
        q = d[extreme] / scale[extreme][..., None]
        L[extreme] = scale[extreme] * np.sqrt(np.einsum("...c,...c->...", q, q))
    return L


def fillet_radii(waypoints: np.ndarray) -> np.ndarray:
    """``R_i`` of Eq. (32) at every interior waypoint of one polyline ``(p, 3)``: shape ``(p − 2,)``.

    ``inf`` at a straight connection, ``0`` next to a zero-length segment (U11).
    """
    W = np.asarray(waypoints, dtype=float)
    d = np.diff(W, axis=0)
    L = vector_lengths(d)
    out = np.zeros(max(W.shape[0] - 2, 0))
    for i in range(out.size):
        out[i] = _fillet_geometry(W[i + 1], d[i], L[i], d[i + 1], L[i + 1])[0]
    return out


def _fillet_geometry(w, d_in, L_in, d_out, L_out):
    """``(R, beta, center, A, B)`` at waypoint ``w``; ``center`` is ``None`` when there is no arc."""
    if L_in == 0 or L_out == 0:
        return 0.0, float("nan"), None, w, w
    q_in, q_out = d_in / L_in, d_out / L_out
    # from sine and cosine: acos alone loses half the digits where the path nearly turns back
    beta = math.atan2(float(np.linalg.norm(np.cross(q_in, q_out))), float(-q_in @ q_out))
    bis = q_out - q_in
    nb = float(np.linalg.norm(bis))
    if nb < 1e-12:  # straight on: beta = pi, any radius fits, no arc to draw
        return math.inf, math.pi, None, w, w
    if beta < 1e-12:  # the path turns back on itself
        return 0.0, beta, None, w, w
    half = 0.5 * min(L_in, L_out)
    R = half * math.tan(beta / 2)
    center = w + (R / math.sin(beta / 2)) * bis / nb
    return R, beta, center, w - half * q_in, w + half * q_out


@dataclass(frozen=True)
class Fillet:
    """The fillet at interior waypoint ``index`` (1-based, as ``w_i``)."""

    index: int
    vertex: np.ndarray
    radius: float
    beta: float
    center: np.ndarray | None
    entry: np.ndarray
    exit: np.ndarray
    possible: bool

    def to_dict(self) -> dict:
        def vec(v):
            return None if v is None else [float(c) for c in v]

        return {"index": self.index, "vertex": vec(self.vertex),
                "radius": self.radius if math.isfinite(self.radius) else None,
                "beta": self.beta if math.isfinite(self.beta) else None,
                "center": vec(self.center), "entry": vec(self.entry), "exit": vec(self.exit),
                "possible": self.possible}


@dataclass(frozen=True)
class SmoothedPath:
    """A smoothed path sampled for output: ``points (N, 3)``, the distance flown along the smoothed
    path ``distance (N,)``, and ``time (N,)`` on the clock of the cost model.

    The cost model times the UCAV along the unsmoothed polyline (U4). ``time`` keeps that clock:
    on straight parts a point has the time of the same point of the polyline; along an arc from
    ``A`` to ``B`` time runs linearly in the angle between the polyline times of ``A`` and ``B``.
    """

    points: np.ndarray
    distance: np.ndarray
    time: np.ndarray
    fillets: list[Fillet] = field(default_factory=list)
    #: ``(N − 1,)``: the sagitta of each chord ``points[j] → points[j+1]`` (the largest distance
    #: of the arc it samples from it, ``R·(1 − cos(φ/2n))``; 0 on straight parts).
    sagitta: np.ndarray | None = None

    @property
    def length(self) -> float:
        return float(self.distance[-1])

    def position_at(self, t) -> np.ndarray:
        """Position(s) at cost-model time(s) ``t`` (linear between samples)."""
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self.time, self.points[:, c]) for c in range(3)], axis=-1)


def smooth_path(waypoints, *, min_turn_radius: float = 0.0, speed: float = 1.0, spacing: float = 0.5) -> SmoothedPath:
    """Replace every interior connection of the polyline ``(p, 3)`` by its fillet arc (Eqs. 30–33),
    sampled about every ``spacing`` map units. ``min_turn_radius`` only sets ``Fillet.possible``."""
    W = np.asarray(waypoints, dtype=float)
    d = np.diff(W, axis=0)
    L = vector_lengths(d)
    cum = np.concatenate([[0.0], np.cumsum(L)])
    fillets = []
    for i in range(1, W.shape[0] - 1):
        R, beta, center, A, B = _fillet_geometry(W[i], d[i - 1], L[i - 1], d[i], L[i])
        ok = bool(connections_possible(d[i - 1], L[i - 1], d[i], L[i], min_turn_radius))
        fillets.append(Fillet(i, W[i].copy(), float(R), float(beta), center, A, B, ok))

    pts, s_poly, sag = [W[0][None]], [np.zeros(1)], []
    cursor, s_cursor = W[0], 0.0
    for f in fillets:
        s_entry = cum[f.index] - float(np.linalg.norm(f.vertex - f.entry))
        _line(pts, s_poly, cursor, f.entry, s_cursor, s_entry, spacing, sag)
        s_exit = cum[f.index] + float(np.linalg.norm(f.exit - f.vertex))
        if f.center is not None:
            _arc(pts, s_poly, f, s_entry, s_exit, spacing, sag)
        cursor, s_cursor = f.exit, s_exit
    _line(pts, s_poly, cursor, W[-1], s_cursor, cum[-1], spacing, sag)
    points = np.concatenate(pts)
    s_poly = np.concatenate(s_poly)
    distance = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    return SmoothedPath(points, distance, s_poly / speed, fillets, np.concatenate(sag))


def _line(pts, s_poly, P, Q, s0, s1, spacing, sag):
    n = max(1, math.ceil(float(np.linalg.norm(Q - P)) / spacing))
    sag.append(np.zeros(n))
    u = np.arange(1, n + 1) / n
    pts.append(P + u[:, None] * (Q - P))
    s_poly.append(s0 + u * (s1 - s0))


def _arc(pts, s_poly, f: Fillet, s0, s1, spacing, sag):
    """Arc from ``entry`` to ``exit`` around ``center``, in the plane of the two segments."""
    u0, u1 = f.entry - f.center, f.exit - f.center
    phi = math.pi - f.beta  # turning angle
    n = max(2, math.ceil(f.radius * phi / spacing))
    u = np.arange(1, n + 1) / n
    w0 = np.sin((1 - u) * phi) / math.sin(phi)
    w1 = np.sin(u * phi) / math.sin(phi)
    sag.append(np.full(n, f.radius * (1.0 - math.cos(0.5 * phi / n))))
    pts.append(f.center + w0[:, None] * u0 + w1[:, None] * u1)
    s_poly.append(s0 + u * (s1 - s0))
