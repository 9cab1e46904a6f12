"""Benchmark baseline: the UCAV cost model as it was before the certified clearance (U12).

Reproduces ``problems/metaswarm_ucav/cost.py`` of commit
66c42e4c74e1a9a5631dc31ad0a0d340b53a87dd (before the terrain interface and the certified clearance),
so that ``bench_ucav.py`` measures the certified cost model against the plain-sampling one side
by side in one run. Not used by the package. The code below is that file verbatim except for
its imports: ``Scenario``, ``connections_possible``, ``fast_error_bound`` and ``height_f32`` come
from today's package (unchanged in what this file uses of them), and ``height`` is the commit's
double-precision Eq. (1) (``problems/metaswarm_ucav/terrain.py`` of the same commit; today's
evaluates ``r`` with ``hypot`` and in another order, so its last bits differ). The scenario's
constants are today's: ``Z_min`` of the bundled cases, from today's Eq. (1), is 3 ulp below the
commit's, so ``C_altitude`` and ``F`` can differ from the commit's in the last bits.
``tests/ucav/test_ucav_sampled_baseline.py`` checks that this file, given the commit's ``Z_min`` and
``Z_max``, gives the same costs, bit for bit, as that commit's own code on paths of the three
bundled cases (skipped when the git history is not there).

The cost of Eq. (2), vectorised over a batch of polylines from S to T.

``F = C_length + C_altitude + C_danger + C_power + C_collision + C_smoothing`` as the spec defines
each term (Eqs. 3–13 with the readings U6, U10, U11, U13). A batch is an array ``W`` of shape
``(n, p, 3)``: ``n`` polylines of ``p`` points each, ``S`` first and ``T`` last; ``p − 2`` is the
number of interior waypoints and ``N_total``. Nothing loops in Python over paths, segments or
samples; large batches are cut into chunks of bounded size, so memory stays bounded.

- ``L_inside`` is exact (U12): on a segment the UCAV and every zone center move linearly in time,
  so the squared horizontal distance is a quadratic in the arc length; its roots give the inside
  interval of each segment × zone, and the union over zones (U10) is taken per segment by
  sorting the intervals.
- ``L_under`` is sampled (U12): each segment of length ``L`` is split into ``ceil(L / step)``
  equal pieces; the clearance ``g = z − z_terrain`` is evaluated at the piece ends, and a piece
  contributes the part of its length where the linear interpolation of ``g`` between its ends is
  negative (all of it when both ends are below, none when both are on or above, the crossing
  point in between otherwise). ``g`` at S and T counts as ``>= 0`` (the endpoints are excluded).
  The terrain is first evaluated in single precision; every sample whose clearance is within the
  error bound of that evaluation, and both ends of every piece that crosses the terrain, are
  recomputed in double precision, so the result is that of the double-precision terrain.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np

from metaswarm.base.errors import ConfigError

from metaswarm_ucav.scenario import Scenario
from metaswarm_ucav.smoothing import connections_possible
from metaswarm_ucav.terrain import fast_error_bound, height_f32


def height(x, y, a: float = 0.2, b: float = 0.1) -> np.ndarray:
    """Eq. (1) in double precision, as the baseline evaluated it."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    r = np.sqrt(x * x + y * y)
    return np.sin(x / 5 + 1) + np.sin(y / 5) + np.cos(a * r) + np.sin(b * r)

DEFAULT_SAMPLE_STEP = 0.5
RECHECK_SAMPLE_STEP = 0.01
#: Sample indices are exact in float32 below 2**24.
MAX_SAMPLES_PER_PATH = 2**24 - 1

#: Keys of a cost breakdown, in the order of the CLI output.
TERM_KEYS = ("length", "altitude", "danger", "power", "collision", "smoothing", "total",
             "L_traj", "L_ST", "A_traj", "L_inside", "L_under", "L_nf", "N_impossible", "N_total", "feasible")


@dataclass(frozen=True)
class CostTerms:
    """Every term of Eq. (2) and the quantities behind them, one entry per path of a batch.

    ``length`` … ``smoothing`` are ``C_length`` … ``C_smoothing``; ``total`` is ``F``.
    """

    length: np.ndarray
    altitude: np.ndarray
    danger: np.ndarray
    power: np.ndarray
    collision: np.ndarray
    smoothing: np.ndarray
    total: np.ndarray
    L_traj: np.ndarray
    L_ST: np.ndarray
    A_traj: np.ndarray
    L_inside: np.ndarray
    L_under: np.ndarray
    L_nf: np.ndarray
    N_impossible: np.ndarray
    N_total: np.ndarray
    feasible: np.ndarray

    def __len__(self) -> int:
        return self.total.shape[0]

    def row(self, i: int = 0) -> dict:
        """The terms of path ``i`` as plain Python numbers, keys in :data:`TERM_KEYS` order."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)[i]
            out[f.name] = bool(v) if v.dtype == bool else int(v) if v.dtype.kind == "i" else float(v)
        return out


class CostModel:
    """The cost of one scenario, with its constants computed once.

    ``CostModel(scenario).terms(W, sample_step)`` evaluates a batch ``W (n, p, 3)`` of polylines
    without checking it (the hot path); :func:`evaluate_polylines` is the checked entry point.
    """

    #: A chunk holds at most this many sample points and this many paths.
    chunk_points = 1 << 18
    chunk_paths = 4096

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.start = np.asarray(scenario.start_point)
        self.target = np.asarray(scenario.target_point)
        self.L_ST = scenario.straight_length
        self.z_min, self.z_max = scenario.z_limits
        self.penalty = scenario.penalty
        self.max_length = scenario.max_length
        self.min_radius = scenario.ucav.min_turn_radius
        self.speed = scenario.ucav.speed
        self.a, self.b = scenario.terrain.a, scenario.terrain.b
        zx, zy, zr, zvx, zvy = scenario.zone_arrays
        self.zone_count = zx.size
        self._zone_x, self._zone_y, self._zone_r2 = zx[:, None], zy[:, None], (zr * zr)[:, None]
        self._zone_vx, self._zone_vy = zvx[:, None], zvy[:, None]
        self._zone_ux, self._zone_uy = (zvx / self.speed)[:, None], (zvy / self.speed)[:, None]
        self.diameter_sum = float(2 * zr.sum())
        self._range = np.arange(0, dtype=np.float32)

    # ------------------------------------------------------------------ batch
    def terms(self, W: np.ndarray, sample_step: float = DEFAULT_SAMPLE_STEP) -> CostTerms:
        """All cost terms of the batch ``W (n, p, 3)`` (unchecked; see :func:`evaluate_polylines`)."""
        n, p, _ = W.shape
        if n == 0:
            empty = np.zeros(0)
            return self._assemble(empty, empty, empty, empty, np.zeros(0, dtype=np.int64), p - 2)
        D = W[:, 1:] - W[:, :-1]
        L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
        finite = np.isfinite(L).all(axis=1)
        if not finite.all():
            return self._with_invalid_rows(W, finite, sample_step)
        out = {k: np.empty(n) for k in ("L_traj", "A_traj", "L_inside", "L_under")}
        n_impossible = np.empty(n, dtype=np.int64)
        for lo, hi in self._chunks(L, sample_step):
            part = self._chunk(W[lo:hi], D[lo:hi], L[lo:hi], sample_step)
            for k in out:
                out[k][lo:hi] = part[k]
            n_impossible[lo:hi] = part["N_impossible"]
        return self._assemble(out["L_traj"], out["A_traj"], out["L_inside"], out["L_under"], n_impossible, p - 2)

    def total(self, W: np.ndarray, sample_step: float = DEFAULT_SAMPLE_STEP) -> np.ndarray:
        """``F`` of every path of the batch ``W (n, p, 3)`` (unchecked)."""
        return self.terms(W, sample_step).total

    def _with_invalid_rows(self, W, finite, sample_step) -> CostTerms:
        """Terms of the rows with finite coordinates; NaN costs (and not feasible) for the others."""
        good = self.terms(W[finite], sample_step)
        values = {}
        for f in fields(CostTerms):
            part = getattr(good, f.name)
            full = np.zeros(W.shape[0], dtype=part.dtype) if part.dtype.kind in "ib" else np.full(W.shape[0], np.nan)
            full[finite] = part
            values[f.name] = full
        return CostTerms(**values)

    def _chunks(self, L: np.ndarray, step: float):
        """Path ranges ``[lo, hi)`` of at most :attr:`chunk_points` samples (at least one path)."""
        n = L.shape[0]
        points = np.maximum(1.0, np.ceil(L / step)).sum(axis=1) + 1
        if points.max(initial=0) > MAX_SAMPLES_PER_PATH:
            raise ConfigError(f"a path needs {points.max():,.0f} collision samples at sample_step {step:g}; "
                              f"at most {MAX_SAMPLES_PER_PATH:,} are supported: use a larger sample_step")
        if n <= 1:
            yield 0, n
            return
        cum = np.cumsum(points)
        lo = 0
        while lo < n:
            before = cum[lo - 1] if lo else 0.0
            hi = int(np.searchsorted(cum, before + self.chunk_points, side="right"))
            hi = min(max(hi, lo + 1), lo + self.chunk_paths, n)
            yield lo, hi
            lo = hi

    def _assemble(self, L_traj, A_traj, L_inside, L_under, n_impossible, n_total) -> CostTerms:
        P = self.penalty
        c_length = np.maximum(0.0, 1.0 - self.L_ST / L_traj)
        c_altitude = (A_traj - self.z_min) / (self.z_max - self.z_min)
        if self.diameter_sum > 0:
            c_danger = np.minimum(1.0, L_inside / self.diameter_sum)
        else:
            c_danger = np.zeros_like(L_traj)
        L_nf = np.maximum(0.0, L_traj - self.max_length)
        c_power = np.where(L_nf > 0, P + L_nf / L_traj, 0.0)
        c_collision = np.where(L_under > 0, P + L_under / L_traj, 0.0)
        c_smoothing = np.where(n_impossible > 0, P + n_impossible / max(n_total, 1), 0.0)
        total = c_length + c_altitude + c_danger + c_power + c_collision + c_smoothing
        n = L_traj.shape[0]
        return CostTerms(
            length=c_length, altitude=c_altitude, danger=c_danger, power=c_power, collision=c_collision,
            smoothing=c_smoothing, total=total, L_traj=L_traj, L_ST=np.full(n, self.L_ST), A_traj=A_traj,
            L_inside=L_inside, L_under=L_under, L_nf=L_nf, N_impossible=n_impossible,
            N_total=np.full(n, n_total, dtype=np.int64), feasible=(L_nf == 0) & (L_under == 0) & (n_impossible == 0),
        )

    # ------------------------------------------------------------------ one chunk
    def _chunk(self, W, D, L, step) -> dict:
        L_traj = L.sum(axis=1)
        z_mid = 0.5 * (W[:, 1:, 2] + W[:, :-1, 2])
        A_traj = np.einsum("nm,nm->n", L, z_mid) / L_traj
        if W.shape[1] > 2:
            possible = connections_possible(D[:, :-1], L[:, :-1], D[:, 1:], L[:, 1:], self.min_radius)
            n_impossible = possible.shape[1] - possible.sum(axis=1)
        else:
            n_impossible = np.zeros(W.shape[0], dtype=np.int64)
        return {"L_traj": L_traj, "A_traj": A_traj, "L_inside": self._inside(W, D, L),
                "L_under": self._under(W, D, L, step), "N_impossible": n_impossible}

    def _inside(self, W, D, L) -> np.ndarray:
        """Exact ``L_inside`` (U10, U12, U13) of every path of the chunk.

        On segment ``j`` at arc length ``s`` (time ``t_j + s/speed``) the horizontal offset of
        the UCAV from zone ``i`` is ``p + u·s`` with ``p = A_j − C_i − V_i t_j`` and ``u =
        (B_j − A_j)_xy / L_j − V_i / speed``; it is inside while ``|u|² s² + 2(p·u) s + |p|² − r_i²
        < 0``, between the two roots (clipped to ``[0, L_j]``). Arrays are laid out ``(zone,
        segment)`` so that every operation runs over long rows.
        """
        n, m = L.shape
        if self.zone_count == 0:
            return np.zeros(n)
        Ls = L.ravel()
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_L = np.where(Ls > 0, 1.0 / Ls, 0.0)
            t0 = ((np.cumsum(L, axis=1) - L) / self.speed).ravel()          # time at segment start
            ux = D[..., 0].ravel() * inv_L - self._zone_ux                   # d(offset)/ds
            uy = D[..., 1].ravel() * inv_L - self._zone_uy
            px = W[:, :-1, 0].ravel() - self._zone_x - self._zone_vx * t0    # offset at s = 0
            py = W[:, :-1, 1].ravel() - self._zone_y - self._zone_vy * t0
            qa = ux * ux
            qa += uy * uy
            qb = px * ux
            qb += py * uy
            qc = px * px
            qc += py * py
            qc -= self._zone_r2
            disc = qb * qb
            disc -= qa * qc
        hit = np.flatnonzero(disc > 0)               # pairs whose line of relative motion meets the circle
        M = Ls.shape[0]
        seg = hit % M
        a, b, c = qa.ravel()[hit], qb.ravel()[hit], qc.ravel()[hit]
        w = np.sqrt(disc.ravel()[hit])
        np.copysign(w, b, out=w)
        w += b
        np.negative(w, out=w)                        # stable roots w/a and c/w (a > 0 where disc > 0)
        r1 = w / a
        r2 = c / w
        lo = np.minimum(r1, r2)
        np.maximum(lo, 0.0, out=lo)
        length = np.maximum(r1, r2)
        np.minimum(length, Ls[seg], out=length)
        length -= lo
        np.maximum(length, 0.0, out=length)
        if not qa.all():                             # constant offset (u = 0): inside all along or never
            zi, sj = np.nonzero(qa == 0)
            inside = qc[zi, sj] < 0
            hit = np.concatenate([hit, (zi * M + sj)[inside]])
            seg = np.concatenate([seg, sj[inside]])
            lo = np.concatenate([lo, np.zeros(inside.sum())])
            length = np.concatenate([length, Ls[sj[inside]]])
        per_segment = np.bincount(seg, weights=length, minlength=M)
        multi = np.flatnonzero(np.bincount(seg[length > 0], minlength=M) > 1)
        if multi.size:                               # segments inside two or more zones: union
            lo_all = np.zeros(qa.size)
            hi_all = np.zeros(qa.size)
            lo_all[hit] = np.where(length > 0, lo, 0.0)
            hi_all[hit] = np.where(length > 0, lo + length, 0.0)
            shape = qa.shape
            per_segment[multi] = _union_length(lo_all.reshape(shape)[:, multi], hi_all.reshape(shape)[:, multi])
        return per_segment.reshape(n, m).sum(axis=1)

    def _under(self, W, D, L, step) -> np.ndarray:
        """Sampled ``L_under`` (U12) of every path of the chunk (see the module docstring).

        Layout: per path, the samples of its ``m`` segments (``ceil(L/step)`` each, from the
        segment start) and then ``T``, all paths one after the other; a piece joins a sample to
        the next one. Samples are classified in single precision; the few that need it are
        recomputed in double precision by :meth:`_clearance`.
        """
        n, p, _ = W.shape
        m = p - 1
        counts = np.ones((n, p), dtype=np.int64)         # m segments, then T as one sample
        counts[:, :m] = np.maximum(1, np.ceil(L / step))
        flat = counts.ravel()
        first = np.cumsum(flat) - flat                   # index of each segment's first sample
        N = int(first[-1]) + 1
        steps = np.zeros((n, p, 3))
        steps[:, :m] = D / counts[:, :m, None]
        starts, steps = W.reshape(-1, 3), steps.reshape(-1, 3)

        rows = np.empty((7, n * p), dtype=np.float32)
        rows[0:3] = starts.T
        rows[3:6] = steps.T
        rows[6] = first                                  # (exact in float32 below 2**24)
        R = np.repeat(rows, flat, axis=1)
        k = np.subtract(self._arange32(N), R[6], out=R[6])   # sample index within its segment
        x, y, z = R[3], R[4], R[5]
        for c in (x, y, z):
            c *= k
        x += R[0]
        y += R[1]
        z += R[2]
        z -= height_f32(x, y, self.a, self.b)            # z is now the clearance g (float32)
        g32 = z
        g32[first.reshape(n, p)[:, [0, m]].ravel()] = np.inf   # S and T: excluded

        tol = fast_error_bound(*np.abs(rows[0:3]).max(axis=1).tolist(), self.a, self.b)
        neg = g32 < 0
        near = np.flatnonzero(np.abs(g32) <= tol)
        if near.size:
            neg[near] = self._clearance(near, first, starts, steps, p) < 0

        piece = np.zeros((n, p))
        piece[:, :m] = L / counts[:, :m]                 # piece length per segment (0 for T)
        both = np.zeros(N, dtype=np.int8)                # pieces below the terrain at both ends
        np.logical_and(neg[:-1], neg[1:], out=both[:-1].view(bool))
        under = np.add.reduceat(both, first, dtype=np.int64).reshape(n, p) * piece
        under = under.sum(axis=1)
        cross = np.flatnonzero(neg[:-1] != neg[1:])      # pieces with exactly one end below
        if cross.size:
            ends = np.concatenate([cross, cross + 1])
            g = self._clearance(ends, first, starts, steps, p)
            g0, g1 = g[: cross.size], g[cross.size :]
            share = (np.maximum(-g0, 0.0) + np.maximum(-g1, 0.0)) / (np.abs(g0) + np.abs(g1))
            seg = np.searchsorted(first, cross, side="right") - 1
            under += np.bincount(seg // p, weights=share * piece.ravel()[seg], minlength=n)
        return under

    def _clearance(self, idx, first, starts, steps, p) -> np.ndarray:
        """Double-precision clearance ``z − z_terrain`` at samples ``idx``; ``>= 0`` at S and T."""
        seg = np.searchsorted(first, idx, side="right") - 1
        k = (idx - first[seg]).astype(float)
        pos = starts[seg] + k[:, None] * steps[seg]
        g = pos[:, 2] - height(pos[:, 0], pos[:, 1], self.a, self.b)
        at_end = ((seg % p == 0) & (k == 0)) | (seg % p == p - 1)
        return np.where(at_end, np.maximum(g, 0.0), g)

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_range"] = np.arange(0, dtype=np.float32)   # scratch, not worth pickling
        return state

    def _arange32(self, N: int) -> np.ndarray:
        """``0, 1, …, N−1`` as float32 (kept between calls)."""
        if self._range.shape[0] < N:
            self._range = np.arange(max(N, 2 * self._range.shape[0]), dtype=np.float32)
        return self._range[:N]


def _union_length(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Length of the union of the intervals ``[lo[i, j], hi[i, j]]`` over ``i``, for each column ``j``.

    Empty intervals must be given as ``lo = hi = 0`` (all intervals lie in ``[0, ∞)``).
    """
    order = np.argsort(lo, axis=0)
    lo = np.take_along_axis(lo, order, axis=0)
    hi = np.take_along_axis(hi, order, axis=0)
    reach = np.maximum.accumulate(hi, axis=0)        # furthest end among the intervals so far
    reach = np.concatenate([np.zeros_like(reach[:1]), reach[:-1]], axis=0)
    return np.maximum(0.0, hi - np.maximum(lo, reach)).sum(axis=0)


@lru_cache(maxsize=16)
def cost_model(scenario: Scenario) -> CostModel:
    """The (cached) :class:`CostModel` of a scenario."""
    return CostModel(scenario)


def as_polylines(scenario: Scenario, waypoints, *, tolerance: float = 1e-6) -> np.ndarray:
    """Check and normalise a polyline ``(p, 3)`` or a batch ``(n, p, 3)`` from S to T.

    The first point must be S and the last T: horizontally within ``tolerance``, with the
    altitude given in the scenario or the one raised by U2 (the raised one is used).
    Raises :class:`~metaswarm.base.errors.ConfigError` naming what is wrong.
    """
    try:
        W = np.array(waypoints, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("waypoints: expected a list of [x, y, z] points of numbers") from None
    if W.ndim == 2:
        W = W[None]
    if W.ndim != 3 or W.shape[2] != 3 or W.shape[1] < 2 or W.shape[0] < 1:
        raise ConfigError(f"waypoints: expected shape (p, 3) or (n, p, 3) with p >= 2 (S ... T), got {W.shape}")
    if not np.all(np.isfinite(W)):
        raise ConfigError("waypoints: every coordinate must be a finite number")
    for label, idx, given, raised in (("first", 0, scenario.start, scenario.start_point),
                                      ("last", -1, scenario.target, scenario.target_point)):
        end = W[:, idx]
        name = "start S" if idx == 0 else "target T"
        ok_xy = np.all(np.abs(end[:, :2] - raised[:2]) <= tolerance)
        ok_z = np.all((np.abs(end[:, 2] - raised[2]) <= tolerance) | (np.abs(end[:, 2] - given[2]) <= tolerance))
        if not (ok_xy and ok_z):
            bad = end[0].tolist()
            raise ConfigError(
                f"waypoints: the {label} point must be the {name} {tuple(round(v, 6) for v in raised.tolist())} "
                f"(or with the scenario altitude {given[2]:g}), got {bad}"
            )
        W[:, idx] = raised
    return W


def evaluate_polylines(scenario: Scenario, waypoints, sample_step: float = DEFAULT_SAMPLE_STEP) -> CostTerms:
    """Cost terms of one polyline ``(p, 3)`` or a batch ``(n, p, 3)``, each from S to T with any
    number ``p − 2 >= 0`` of interior waypoints (checked, see :func:`as_polylines`)."""
    if not (isinstance(sample_step, (int, float)) and np.isfinite(sample_step) and sample_step > 0):
        raise ConfigError(f"sample_step = {sample_step!r} is invalid: must be a finite number > 0")
    return cost_model(scenario).terms(as_polylines(scenario, waypoints), float(sample_step))
