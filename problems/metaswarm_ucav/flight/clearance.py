"""Certified clearance of what the UCAV flies: the polyline with its fillet arcs (Section 5).

The cost model certifies straight segments (U12, :meth:`.Terrain.under_length`); the UCAV
flies the smoothed path, whose fillet arcs cut the corners of the polyline. An arc is certified
through its chords: take ``K`` chords of the arc, each with its sagitta ``s`` (the largest
distance of the arc from the chord, ``s = R·(1 − cos(φ/2K))`` for an arc of radius ``R`` and
turning angle ``φ``). Every point ``p`` of the arc has a point ``q`` of its chord with ``|p − q|
<= s``, so with a bound ``G`` of the terrain's slope (``|∇z_terrain| <= G``)

    g(p) = p_z − z_terrain(p_xy) >= g(q) − |p_z − q_z| − G·|p_xy − q_xy| >= g(q) − s·√(1 + G²).

The chord lowered by ``m = s·√(1 + G²)`` is a straight segment: if the terrain certifies it
(``under_length = 0``: no point deeper than the tolerance, U12) the arc is certified with the
same guarantee. A point of the chord itself lies in the same envelope, so the check covers the
sampled track of the simulation as well as the arc. The length reported under the terrain is
that of the lowered chords: an upper bound of the arc's (``L_under > 0`` may be a false alarm
within ``m`` of the ground; ``0`` is a proof).

:func:`slope_bound` gives ``G`` for the terrain of Eq. (1) (``√2/5 + |a| + |b|``) and for a
bilinear height grid (the largest node difference per cell along each axis); a nearest-node grid
has steps and no bound, and is refused. :func:`fillet_chords` builds the chords of a batch of
polylines (vectorised, the planner's cost); :func:`certified_under` checks chords with
sagittas (the planner's batch and the flown track of :mod:`.simulate`).

The certified check of arcs belongs with the terrain (``metaswarm_ucav.terrain``: a
``Terrain.slope_bound`` beside ``curvature_bound``); it lives here until it moves there.
"""

from __future__ import annotations

import math

import numpy as np

from metaswarm.base.errors import ConfigError

from ..smoothing import vector_lengths

#: Chords per fillet arc in the planner's check of the smoothed path.
CHORDS_PER_ARC = 8


def slope_bound(terrain) -> float:
    """``G >= |∇z_terrain|`` everywhere (module docstring); ConfigError when none is known."""
    from ..terrain import GridTerrain, SineTerrain

    if isinstance(terrain, SineTerrain):
        # ∇ of sin(x/5 + 1) + sin(y/5) has norm <= √2/5; that of cos(a·r) + sin(b·r) is radial,
        # (−a·sin(a·r) + b·cos(b·r))·r̂, of norm <= |a| + |b| (two different angles).
        return math.sqrt(2.0) / 5.0 + abs(terrain.a) + abs(terrain.b)
    if isinstance(terrain, GridTerrain) and terrain.grid.interpolation == "bilinear":
        # Bilinear in each cell: ∂z/∂x is linear in y between the differences along the
        # cell's two x edges, so its largest value is a node difference over c_x (same for y).
        H = terrain.grid.heights
        cx, cy = terrain.grid.cell_size
        gx = float(np.abs(np.diff(H, axis=1)).max()) / cx
        gy = float(np.abs(np.diff(H, axis=0)).max()) / cy
        return math.hypot(gx, gy)
    raise ConfigError(f"flight: no slope bound is known for the terrain {terrain!r}, so the fillet arcs the UCAV "
                      "flies cannot be certified (a nearest-node grid has steps: use interpolation = 'bilinear')")


def fillet_chords(W: np.ndarray, chords: int = CHORDS_PER_ARC) -> tuple[np.ndarray, np.ndarray]:
    """The smoothed path of each polyline of ``W (n, p, 3)`` as chords: points ``(n, M, 3)`` with
    ``M = 2 + (p − 2)(chords + 1)`` (S, each arc from its entry ``A`` to its exit ``B`` in
    ``chords`` pieces, T) and the sagitta of each of the ``M − 1`` chords (0 on straight parts).

    The arcs are those of :func:`metaswarm_ucav.smoothing.smooth_path` (Eqs. 30–33):
    ``A = w − τ q_in``, ``B = w + τ q_out``, ``τ = min(L_in, L_out)/2``, radius ``τ/tan(φ/2)``
    for the turning angle ``φ``. A connection next to a zero-length segment has no arc.
    """
    W = np.asarray(W, dtype=float)
    n, p, _ = W.shape
    if p <= 2:
        return W.copy(), np.zeros((n, max(p - 1, 0)))
    d_in = W[:, 1:-1] - W[:, :-2]
    d_out = W[:, 2:] - W[:, 1:-1]
    L_in = vector_lengths(d_in)
    L_out = vector_lengths(d_out)
    ok = (L_in > 0) & (L_out > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        q_in = np.where(ok[..., None], d_in / L_in[..., None], 0.0)
        q_out = np.where(ok[..., None], d_out / L_out[..., None], 0.0)
    tau = np.where(ok, 0.5 * np.minimum(L_in, L_out), 0.0)
    w = W[:, 1:-1]
    A = w - tau[..., None] * q_in
    B = w + tau[..., None] * q_out
    cross = np.linalg.norm(np.cross(q_in, q_out), axis=2)
    phi = np.arctan2(cross, np.einsum("nkc,nkc->nk", q_in, q_out))          # turning angle, [0, π]
    u = np.arange(chords + 1) / chords
    # In the plane of the turn (e1 = q_in, e2 ⊥ e1 towards q_out) the arc from A is
    # A + R·sin(u·φ)·e1 + R·(1 − cos(u·φ))·e2, u ∈ [0, 1], which ends at B.
    bend = (phi > 1e-9) & (phi < math.pi - 1e-9) & ok
    with np.errstate(invalid="ignore", divide="ignore"):
        e2 = q_out - np.einsum("nkc,nkc->nk", q_out, q_in)[..., None] * q_in
        e2 = np.where(bend[..., None], e2 / np.linalg.norm(e2, axis=2, keepdims=True), 0.0)
        R = np.where(bend, tau / np.tan(0.5 * phi), 0.0)
    a = u[None, None, :] * phi[..., None]                                    # (n, k, K+1)
    along = np.where(bend[..., None], R[..., None] * np.sin(a), u[None, None, :] * (2 * tau)[..., None])
    side = np.where(bend[..., None], R[..., None] * (1 - np.cos(a)), 0.0)
    arc = A[:, :, None, :] + along[..., None] * q_in[:, :, None, :] + side[..., None] * e2[:, :, None, :]
    back = ok & (phi >= math.pi - 1e-9)        # turns back on itself: no arc, the path runs to w (as smooth_path)
    A = np.where(back[..., None], w, A)
    B = np.where(back[..., None], w, B)
    straight = ~bend
    if straight.any():   # (almost) no turn, a turn back, or no arc: the chord A → B itself
        lin = A[:, :, None, :] + u[None, None, :, None] * (B - A)[:, :, None, :]
        arc = np.where(straight[:, :, None, None], lin, arc)
    arc[:, :, -1] = B                                                       # exact exits
    k = p - 2
    points = np.concatenate([W[:, :1], arc.reshape(n, k * (chords + 1), 3), W[:, -1:]], axis=1)
    # per chord of arc i; on an almost straight connection the whole arc's sagitta R·(1 − cos(φ/2))
    # = τ·tan(φ/4)·cos(φ/2) bounds its distance from the chord A → B
    nearly = ok & ~bend & ~back
    sag_arc = np.where(bend, R * (1 - np.cos(0.5 * phi / chords)),
                       np.where(nearly, tau * np.tan(0.25 * phi) * np.cos(0.5 * phi), 0.0))
    sag = np.zeros((n, points.shape[1] - 1))
    # chords: S→A_1 (0), K arc chords of arc 1, B_1→A_2 (0), …, B_k→T (0)
    for i in range(k):
        lo = 1 + i * (chords + 1)
        sag[:, lo:lo + chords] = sag_arc[:, i:i + 1]
    return points, sag


def arc_chord_mask(waypoints: int, chords: int = CHORDS_PER_ARC) -> np.ndarray:
    """Which chords of :func:`fillet_chords` of a ``waypoints``-point polyline sample arcs."""
    k = max(waypoints - 2, 0)
    mask = np.zeros(2 + k * (chords + 1) - 1, dtype=bool)
    for i in range(k):
        lo = 1 + i * (chords + 1)
        mask[lo:lo + chords] = True
    return mask


def certified_under(terrain, points: np.ndarray, sagitta: np.ndarray, step: float, tolerance: float, *,
                    exclude_start: bool = True, exclude_end: bool = True, slope: float | None = None,
                    only: np.ndarray | None = None, height: float = 0.0) -> np.ndarray:
    """Length below the terrain of the envelope of each path of ``points (n, M, 3)`` whose chords
    have ``sagitta (n, M − 1)`` (module docstring): ``0`` certifies that no point of the arcs
    (nor of the chords) lies deeper than ``tolerance``. ``exclude_start``/``exclude_end``: S and
    T themselves count as clear (U2), as in the cost model. ``only``: a mask ``(M − 1,)`` of the
    chords to check (the others count 0). ``height``: the envelope must keep this far above the
    terrain (the chords are lowered by it too)."""
    P = np.asarray(points, dtype=float)
    n, M, _ = P.shape
    if M < 2:
        return np.zeros(n)
    G = slope_bound(terrain) if slope is None else slope
    margin = np.asarray(sagitta, dtype=float) * math.sqrt(1.0 + G * G) + float(height)
    starts = P[:, :-1].copy()
    ends = P[:, 1:].copy()
    starts[..., 2] -= margin
    ends[..., 2] -= margin
    first = np.zeros((n, M - 1), dtype=bool)
    last = np.zeros((n, M - 1), dtype=bool)
    first[:, 0] = exclude_start
    last[:, -1] = exclude_end
    sel = np.ones(M - 1, dtype=bool) if only is None else np.asarray(only, dtype=bool)
    m = int(sel.sum())
    if m == 0:
        return np.zeros(n)
    under, _ = terrain.under_length(starts[:, sel].reshape(-1, 3), ends[:, sel].reshape(-1, 3), step,
                                    exclude_start=first[:, sel].ravel(), exclude_end=last[:, sel].ravel(),
                                    tolerance=tolerance, with_error=False)
    return under.reshape(n, m).sum(axis=1)
