"""The cost of Eq. (2), vectorised over a batch of polylines from S to T.

``F = C_length + C_altitude + C_danger + C_power + C_collision + C_smoothing`` as the spec defines
each term (Eqs. 3–13 with the readings U6, U10, U11, U13). A batch is an array ``W`` of shape
``(n, p, 3)``: ``n`` polylines of ``p`` points each, ``S`` first and ``T`` last; ``p − 2`` is the
number of interior waypoints and ``N_total``. Nothing loops in Python over paths, segments or
samples; large batches are cut into chunks of bounded size, so memory stays bounded.
One module because the batch, its chunks and the numpy reference of its compiled stages
(:func:`geometry_numpy`, :func:`compiled_geometry_is_numpys`) are one contract: the same bits
whichever way a batch goes.

- ``L_inside`` is exact (U12): on a segment the UCAV and every zone center move linearly in time,
  so the squared horizontal distance is a quadratic in the arc length; its roots give the inside
  interval of each segment × zone, and the union over zones (U10) is taken per segment by
  sorting the intervals: one compiled pass, :func:`.inside_kernel.inside_lengths`.
- The segment vectors and lengths, ``L_traj``, ``A_traj`` and the turn checks of ``C_smoothing``
  are one compiled pass per path (:meth:`CostModel.geometry`,
  :func:`.cost_kernel.path_geometry`) that reproduces numpy's summation orders, so the bits of
  :func:`geometry_numpy`, the numpy expressions it replaced.
- ``L_under`` comes from the scenario's terrain (:attr:`.Scenario.terrain_model`, a
  :class:`~.terrain.Terrain`): one call of :meth:`~.terrain.Terrain.under_length` over all
  segments of the chunk, S excluded from the first segment and T from the last, with the error
  bound for :meth:`CostModel.terms` and without it for :meth:`CostModel.total` (a terrain may
  have a faster path for that case: :class:`~.terrain.SineTerrain` does). The cost model knows
  nothing of the terrain's formula.
- :meth:`CostModel.constrained` and :meth:`CostModel.total` run every pass above in one compiled
  call (:mod:`.call_kernel`, the same bits) when the terrain names the compiled pass of its
  totals-only ``under_length`` (:meth:`~.terrain.Terrain.compiled_under_length`: the coarse pass
  of :class:`~.terrain.SineTerrain`, the walk of :class:`~.terrain.GridTerrain`); the call hands
  back to the passes one by one every batch they treat otherwise.
"""

from __future__ import annotations

import importlib
import inspect
import math
from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np

from metaswarm.base.errors import ConfigError
from metaswarm.base.limits import MAX_MAGNITUDE

from .scenario import Scenario
from .terrain.certified import MAX_SEGMENT_SAMPLES, checked_step
from .smoothing import connections_possible

DEFAULT_SAMPLE_STEP = 0.5
#: ``x.sum(...)`` is this reduction behind a Python wrapper: called directly, on arrays of one
#: value per path, it saves the wrapper's share of a small call.
_add = np.add.reduce
RECHECK_SAMPLE_STEP = 0.01
#: Sample indices are exact in float32 below 2**24.
MAX_SAMPLES_PER_PATH = 2**24 - 1


def check_path_samples(terrain, longest: float, segments: int, sample_step: float, extent: str) -> None:
    """Refuse, before any work, a scenario whose paths could need more than
    :data:`MAX_SAMPLES_PER_PATH` collision samples: ``segments`` segments of at most ``longest``
    each, at ``sample_step``; ``extent`` names what makes a segment that long (in the message).
    Nothing to check for a terrain that does not sample its segments (:attr:`.Terrain.samples_segments`)."""
    if not getattr(terrain, "samples_segments", True):
        return
    if not math.isfinite(longest):
        raise ConfigError(f"this scenario's extent overflows ({extent}): a path's length is not a finite number")
    need = longest / sample_step
    if not need < MAX_SAMPLES_PER_PATH or segments * math.ceil(need) + 1 > MAX_SAMPLES_PER_PATH:
        raise ConfigError(f"sample_step = {sample_step:g} is too small for this scenario: a segment can be up to "
                          f"{longest:.6g} long ({extent}), so a path could need more than "
                          f"{MAX_SAMPLES_PER_PATH:,} collision samples; use a larger sample_step")


#: The constraint values of :meth:`CostModel.constrained`, in the order their penalties are added (C4).
CONSTRAINT_KEYS = ("L_nf/L_traj", "L_under/L_traj", "N_impossible/N_total")
#: Keys of a cost breakdown, in the order of the CLI output.
TERM_KEYS = ("length", "altitude", "danger", "power", "collision", "smoothing", "total",
             "L_traj", "L_ST", "A_traj", "L_inside", "L_under", "L_under_error", "L_nf", "N_impossible", "N_total", "feasible")


@dataclass(frozen=True)
class CostTerms:
    """Every term of Eq. (2) and the quantities behind them, one entry per path of a batch.

    ``length`` … ``smoothing`` are ``C_length`` … ``C_smoothing``; ``total`` is ``F``.
    ``L_under_error`` bounds ``|L_under − ℓ|``, ``ℓ`` the exact length below the terrain (U12);
    ``L_under = 0`` (and so ``feasible``) is certified whatever the error bound.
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
    L_under_error: np.ndarray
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

    #: A chunk holds at most this many sample points (for a terrain that samples its segments,
    #: :attr:`.Terrain.samples_segments`) and this many paths.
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
        self.terrain = scenario.terrain_model
        #: a terrain written before ``under_length`` took ``vectors=`` is called without it
        self._terrain_takes_vectors = takes_vectors(self.terrain)
        #: whether chunks are bounded by samples as well as by paths (:meth:`_chunks`)
        self._terrain_samples = bool(getattr(self.terrain, "samples_segments", True))
        #: a terrain written before :meth:`~.terrain.Terrain.compiled_under_length` has none
        self._terrain_names_its_pass = callable(getattr(self.terrain, "compiled_under_length", None))
        self.tolerance = scenario.terrain.clearance_tolerance
        self._masks: dict = {}
        self._call_constants: np.ndarray | None = None      # of the one compiled call (:meth:`_one_call`)
        zx, zy, zr, zvx, zvy = scenario.zone_arrays
        self.zone_count = zx.size
        self._zones = tuple(np.ascontiguousarray(v, dtype=float) for v in
                            (zx, zy, zr * zr, zvx, zvy, zvx / self.speed, zvy / self.speed))
        #: the same zone arrays as rows of one table, for the compiled pass (one argument, not seven)
        self._zone_table = np.ascontiguousarray(np.stack(self._zones).reshape(7, self.zone_count))
        self.diameter_sum = float(2 * zr.sum())

    # ------------------------------------------------------------------ batch
    def terms(self, W: np.ndarray, sample_step: float = DEFAULT_SAMPLE_STEP) -> CostTerms:
        """All cost terms of the batch ``W (n, p, 3)``, ``L_under`` with its error bound
        (unchecked; see :func:`evaluate_polylines`)."""
        n, p, _ = W.shape
        if n == 0:
            empty = np.zeros(0)
            return self._assemble(empty, empty, empty, empty, empty, np.zeros(0, dtype=np.int64), p - 2)
        D, L, L_traj, *per_path = self.geometry(W)
        finite = np.isfinite(L).all(axis=1)
        if not finite.all():
            return self._with_invalid_rows(W, finite, sample_step)
        parts = self._evaluate(W, D, L, sample_step, True, L_traj, per_path)
        return self._assemble(*parts, p - 2)

    def total(self, W: np.ndarray, sample_step: float = DEFAULT_SAMPLE_STEP) -> np.ndarray:
        """``F`` of every path of the batch ``W (n, p, 3)`` (unchecked): the same value as
        ``terms(W).total``, without the other terms and the error bound of ``L_under``."""
        objective, G, F = self._constrained(W, sample_step, True)
        return self.penalised(objective, G) if F is None else F

    def constrained(self, W: np.ndarray, sample_step: float = DEFAULT_SAMPLE_STEP) -> tuple[np.ndarray, np.ndarray]:
        """The constrained form of Eq. (2) (spec C4) of the batch ``W (n, p, 3)`` (unchecked):
        the objective ``C_length + C_altitude + C_danger`` (n,) and the constraint values
        ``G (n, 3)``, columns :data:`CONSTRAINT_KEYS` (``L_nf/L_traj``, U6; ``L_under/L_traj``,
        certified, U12; ``N_impossible/N_total``, U11), each met when ``≤ 0`` (they are never
        negative). :meth:`penalised` gives back ``F``."""
        objective, G, _ = self._constrained(W, sample_step, False)
        return objective, G

    def _constrained(self, W: np.ndarray, sample_step: float, with_total: bool):
        """:meth:`constrained`, and ``F`` of :meth:`penalised` when ``with_total`` (else, or for a
        batch the compiled stage does not take, ``None``)."""
        n, p, _ = W.shape
        if n == 0:
            return self._constrained_from_terms(W, sample_step)
        one_call = self._one_call(W, sample_step, with_total)
        if one_call is not None:
            return one_call
        D, L, L_traj, *per_path = self.geometry(W)
        length_sum = float(_add(L_traj))
        if not math.isfinite(length_sum):  # a NaN or inf length makes the sum NaN or inf
            return self._constrained_from_terms(W, sample_step)
        L_traj, A_traj, L_inside, L_under, _, n_impossible = self._evaluate(W, D, L, sample_step, False, L_traj,
                                                                            per_path, length_sum)
        objective, G, F = _kernel("cost_kernel").objective_and_constraints(
            L_traj, A_traj, L_inside, L_under, n_impossible, float(self.L_ST), float(self.z_min),
            float(self.z_max - self.z_min), float(self.diameter_sum), float(self.max_length), max(p - 2, 1),
            float(self.penalty), with_total)
        return objective, G, (F if with_total else None)

    def _one_call(self, W: np.ndarray, sample_step, with_total: bool):
        """:meth:`_constrained` in one compiled call (:mod:`.call_kernel`) where it applies: the
        terrain names the compiled pass of its totals (:meth:`~.terrain.Terrain.compiled_under_length`),
        ``W`` is a C-contiguous float64 batch of at least two points per path, the compiled geometry
        numpy's (:func:`compiled_geometry_is_numpys`) and the step a number; else, or for a batch
        the call hands back (module docstring of :mod:`.call_kernel`), ``None``."""
        compiled = self.terrain.compiled_under_length() if self._terrain_names_its_pass else None
        if (compiled is None or W.dtype != np.float64 or not W.flags.c_contiguous or W.shape[1] < 2
                or not isinstance(sample_step, (int, float)) or not compiled_geometry_is_numpys()):
            return None
        kind, arguments = compiled
        entry = _kernel("call_kernel").ENTRIES.get(kind)
        if entry is None:
            return None
        if self._call_constants is None:
            self._call_constants = np.array([
                self.min_radius, self.tolerance, self.speed, self.L_ST, self.z_min, self.z_max - self.z_min,
                self.diameter_sum, self.max_length, self.penalty, MAX_SAMPLES_PER_PATH, MAX_SEGMENT_SAMPLES],
                dtype=float)
        n, p, _ = W.shape
        ok, objective, G, F = entry(W, float(sample_step), *self._excluded(n, p - 1), self._zone_table,
                                    self._call_constants, self.chunk_paths, self.chunk_points, with_total, *arguments)
        if not ok:
            return None
        return objective, G, (F if with_total else None)

    def _constrained_from_terms(self, W: np.ndarray, sample_step: float):
        """:meth:`_constrained` of an empty batch or of one with a NaN or infinite length, from
        :meth:`terms` (which gives such rows NaN costs)."""
        n, p, _ = W.shape
        t = self.terms(W, sample_step)
        objective = t.length + t.altitude + t.danger
        return objective, np.stack([t.L_nf / t.L_traj, t.L_under / t.L_traj,
                                    t.N_impossible / max(p - 2, 1)], axis=1).reshape(n, 3), None

    def penalised(self, objective: np.ndarray, G: np.ndarray) -> np.ndarray:
        """``F`` of Eq. (2) from :meth:`constrained`: ``P + g_j`` added onto the objective for each
        violated constraint, left to right (power, collision, smoothing), the floating-point
        order of :meth:`terms` (the ``penalty`` method's ``"constraint"`` form, C4)."""
        P = self.penalty
        F = np.array(objective, dtype=float, copy=True)
        violated = G > 0
        if violated.any():  # one test of the whole batch: a feasible batch adds nothing
            for j in np.flatnonzero(violated.any(axis=0)).tolist():
                F += np.where(violated[:, j], P + G[:, j], 0.0)
        return F

    def geometry(self, W: np.ndarray) -> tuple:
        """``(D (n, m, 3), L (n, m), L_traj (n,), A_traj (n,), N_impossible (n,), starts (n·m, 3),
        ends (n·m, 3))`` of the batch ``W (n, p, 3)``: segment vectors and lengths, Eq. (3)'s
        length, Eq. (5)'s mean altitude, U11's impossible connections and the segments' end
        points, in one compiled pass per path
        (:func:`.cost_kernel.path_geometry`) that gives the bits of :func:`geometry_numpy`; a batch
        of another dtype than float64, or a numpy whose sums the compiled pass does not reproduce
        (:func:`compiled_geometry_is_numpys`), goes through :func:`geometry_numpy` itself."""
        if W.dtype != np.float64 or not compiled_geometry_is_numpys():
            return geometry_numpy(W, self.min_radius)
        return _kernel("cost_kernel").path_geometry(W, float(self.min_radius), W.shape[1] > 2)

    def _evaluate(self, W, D, L, step, with_error: bool, L_traj: np.ndarray | None = None, per_path=None,
                  length_sum: float | None = None):
        """``L_traj, A_traj, L_inside, L_under, L_under_error (None without with_error),
        N_impossible`` of a batch, chunk by chunk (``L_traj``: ``L.sum(axis=1)``, ``per_path``:
        ``(A_traj, N_impossible, starts, ends)`` of :meth:`geometry`, and ``length_sum``:
        ``L_traj.sum()``, if the caller has them). A step that is not a finite number > 0 is a
        :class:`~metaswarm.base.errors.ConfigError` naming it, before anything is sized from it."""
        step = checked_step(step)
        n = W.shape[0]
        if L_traj is None:
            L_traj = _add(L, axis=1)
        if self._one_chunk(L_traj, L.shape[1], step, length_sum):
            return self._chunk(W, D, L, step, with_error, L_traj, per_path)
        chunks = list(self._chunks(L, step))
        if len(chunks) == 1:
            return self._chunk(W, D, L, step, with_error, L_traj, per_path)
        out = [np.empty(n) for _ in range(5)] + [np.empty(n, dtype=np.int64)]
        for lo, hi in chunks:
            m = L.shape[1]
            part_per_path = None if per_path is None else (per_path[0][lo:hi], per_path[1][lo:hi],
                                                           per_path[2][lo * m:hi * m], per_path[3][lo * m:hi * m])
            for k, part in enumerate(self._chunk(W[lo:hi], D[lo:hi], L[lo:hi], step, with_error, L_traj[lo:hi],
                                                 part_per_path)):
                if part is not None:
                    out[k][lo:hi] = part
        if not with_error:
            out[4] = None
        return tuple(out)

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

    def _one_chunk(self, L_traj: np.ndarray, m: int, step: float, length_sum: float | None = None) -> bool:
        """True if the batch is one chunk of :meth:`_chunks` with no path over
        :data:`MAX_SAMPLES_PER_PATH`, told from an upper bound of the samples without counting
        them: a path of ``m`` segments has at most ``L_traj/step + m + 1`` (``max(1, ceil(v)) <= v + 1``);
        the margin covers the rounding of the bound. False: count them (:meth:`_chunks`).
        ``length_sum`` is ``L_traj.sum()`` if the caller has it. For a terrain that does not
        sample its segments, one chunk is at most :attr:`chunk_paths` paths."""
        n = L_traj.shape[0]
        if n > self.chunk_paths:
            return False
        if not self._terrain_samples:
            return True
        # the bound of the whole batch bounds each path's too: one sum, no array of bounds
        if length_sum is None:
            length_sum = float(_add(L_traj))
        bound = length_sum / step * (1 + 1e-9) + n * (m + 2)
        return bound <= (MAX_SAMPLES_PER_PATH if n <= 1 else min(self.chunk_points, MAX_SAMPLES_PER_PATH))

    def _chunks(self, L: np.ndarray, step: float):
        """Path ranges ``[lo, hi)`` of at most :attr:`chunk_paths` paths and, for a terrain that
        samples its segments, at most :attr:`chunk_points` samples (at least one path)."""
        n = L.shape[0]
        if not self._terrain_samples:
            yield from ((lo, min(lo + self.chunk_paths, n)) for lo in range(0, max(n, 1), self.chunk_paths))
            return
        points = np.maximum(1.0, np.ceil(L / step)).sum(axis=1) + 1
        if points.max(initial=0) > MAX_SAMPLES_PER_PATH:
            raise ConfigError(f"a path needs {points.max():,.0f} collision samples at sample_step {step:g}; "
                              f"at most {MAX_SAMPLES_PER_PATH:,} are supported: use a larger sample_step")
        if n <= 1 or (n <= self.chunk_paths and points.sum() <= self.chunk_points):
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

    def _assemble(self, L_traj, A_traj, L_inside, L_under, L_under_error, n_impossible, n_total) -> CostTerms:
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
            L_inside=L_inside, L_under=L_under, L_under_error=L_under_error, L_nf=L_nf, N_impossible=n_impossible,
            N_total=np.full(n, n_total, dtype=np.int64), feasible=(L_nf == 0) & (L_under == 0) & (n_impossible == 0),
        )

    # ------------------------------------------------------------------ one chunk
    def _chunk(self, W, D, L, step, with_error: bool, L_traj: np.ndarray, per_path=None) -> tuple:
        if per_path is None:
            per_path = geometry_numpy(W, self.min_radius, D, L, L_traj)[3:]
        A_traj, n_impossible, starts, ends = per_path
        L_under, L_under_error = self._under(W, step, with_error, (D.reshape(-1, 3), L.reshape(-1)), starts, ends)
        return L_traj, A_traj, self._inside(W, D, L), L_under, L_under_error, n_impossible

    def _inside(self, W, D, L) -> np.ndarray:
        """Exact ``L_inside`` (U10, U12, U13) of every path of the chunk
        (:func:`.inside_kernel.inside_totals`: the sum over segments of
        :func:`.inside_kernel.inside_lengths`, numpy's ``sum(axis=1)`` bit for bit)."""
        if self.zone_count == 0:
            return np.zeros(L.shape[0])
        if W.dtype != np.float64:
            return _add(_kernel("inside_kernel").inside_lengths(W, D, L, *self._zones, self.speed), axis=1)
        return _kernel("inside_kernel").inside_totals(W, D, L, self._zone_table, self.speed)

    def _under(self, W, step, with_error: bool, vectors=None, starts=None, ends=None):
        """``L_under`` of every path of the chunk: the terrain's :meth:`~.terrain.Terrain.under_length`
        of all segments, S excluded from the first and T from the last (Eq. 11); ``vectors``, the
        segments' vectors and lengths ``(k, 3), (k,)`` as :meth:`terms` computed them, are handed
        on (the values the terrain would compute), and so are ``starts``, ``ends``, the segments'
        end points ``(k, 3)``, when given (``W[:, :-1]`` and ``W[:, 1:]`` in one array each)."""
        n, p, _ = W.shape
        m = p - 1
        exclude_start, exclude_end = self._excluded(n, m)
        extra = {"vectors": vectors} if self._terrain_takes_vectors else {}
        if starts is None:
            starts, ends = W[:, :-1].reshape(-1, 3), W[:, 1:].reshape(-1, 3)
        under, error = self.terrain.under_length(starts, ends, step,
                                                 exclude_start=exclude_start, exclude_end=exclude_end,
                                                 tolerance=self.tolerance, with_error=with_error, **extra)
        return _add(under.reshape(n, m), axis=1), (error.reshape(n, m).sum(axis=1) if with_error else None)


    def _excluded(self, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
        """Masks of the first and of the last segment of each of ``n`` paths of ``m`` segments."""
        key = (n, m)
        if key not in self._masks:
            if len(self._masks) > 64:
                self._masks.clear()
            start = np.zeros((n, m), dtype=bool)
            start[:, 0] = True
            end = np.zeros((n, m), dtype=bool)
            end[:, -1] = True
            self._masks[key] = (start.ravel(), end.ravel())
        return self._masks[key]


def geometry_numpy(W: np.ndarray, min_radius: float, D=None, L=None, L_traj=None) -> tuple:
    """:meth:`CostModel.geometry` in numpy (the reference its compiled pass reproduces):
    ``D = W[:, 1:] − W[:, :-1]``, ``L = sqrt(einsum(D, D))``, ``L_traj = L.sum(axis=1)``,
    ``A_traj = einsum(L, z_mid)/L_traj`` (Eq. 5, ``z_mid`` the segments' mid altitudes) and
    ``N_impossible``, the connections :func:`.smoothing.connections_possible` refuses (U11), and
    the segments' ``starts`` and ``ends`` ``(n·m, 3)``; ``D``, ``L``, ``L_traj`` are computed
    unless given."""
    if D is None:
        D = W[:, 1:] - W[:, :-1]
    if L is None:
        L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
    if L_traj is None:
        L_traj = _add(L, axis=1)
    z_mid = 0.5 * (W[:, 1:, 2] + W[:, :-1, 2])
    A_traj = np.einsum("nm,nm->n", L, z_mid) / L_traj
    if W.shape[1] > 2:
        possible = connections_possible(D[:, :-1], L[:, :-1], D[:, 1:], L[:, 1:], min_radius)
        n_impossible = possible.shape[1] - _add(possible, axis=1)
    else:
        n_impossible = np.zeros(W.shape[0], dtype=np.int64)
    return D, L, L_traj, A_traj, n_impossible, W[:, :-1].reshape(-1, 3), W[:, 1:].reshape(-1, 3)


@lru_cache(maxsize=1)
def compiled_geometry_is_numpys() -> bool:
    """Whether :func:`.cost_kernel.path_geometry` gives the bits of :func:`geometry_numpy` with
    this numpy on this CPU, checked once per process on paths whose sums round differently in
    any other order (lengths over 16 orders of magnitude; 1 to 300 segments, through numpy's
    blocks of 8 and 128). The compiled pass reproduces the summation orders of numpy's x86-64
    builds (two float64 lanes, no fused multiply-add); a numpy built otherwise (another CPU,
    another version's kernels) keeps the numpy stages, and so the same costs as before."""
    rng = np.random.default_rng(20260101)
    kernel = _kernel("cost_kernel")
    for m in (1, 2, 3, 7, 8, 9, 11, 16, 17, 81, 129, 300):
        W = np.cumsum(rng.standard_normal((4, m + 1, 3)) * 10.0 ** rng.integers(-8, 8, (4, m + 1, 1)), axis=1)
        for expected, got in zip(geometry_numpy(W, 0.5), kernel.path_geometry(W, 0.5, m > 1)):
            if not np.array_equal(expected, got):
                return False
    return True


def takes_vectors(terrain) -> bool:
    """Whether ``terrain.under_length`` takes the ``vectors=`` the cost model can hand it (a
    terrain written before it existed does not)."""
    parameters = inspect.signature(terrain.under_length).parameters
    return "vectors" in parameters or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values())


_kernels: dict = {}


def _kernel(name: str):
    """The compiled module ``name`` of this package (``cost_kernel``, ``inside_kernel``, ``call_kernel``), imported
    on first use: numba loads only when a cost is computed, then a dictionary look-up per call
    instead of an import statement."""
    module = _kernels.get(name)
    if module is None:
        module = _kernels[name] = importlib.import_module(f".{name}", __package__)
    return module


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
    if np.abs(W).max() > MAX_MAGNITUDE:
        raise ConfigError(f"waypoints: a coordinate is {np.abs(W).max():.3g} map units from the origin; "
                          f"at most {MAX_MAGNITUDE:g} is supported")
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
