"""The terrain of Eq. (1) as a :class:`~.interface.Terrain`, with its evaluations in double and single precision.

:class:`SineTerrain` is Eq. (1), ``z(x, y) = sin(x/5 + 1) + sin(y/5) + cos(a·r) + sin(b·r)``
with ``r = sqrt(x² + y²)`` (U1). Two evaluations of it are provided:

- :func:`height`: double precision; used for ``Z_min``/``Z_max``, for raising the endpoints
  (U2), for figures, and as the reference.
- :func:`height_f32` with :func:`fast_error_bound`: single precision (``numpy.sin`` on float32
  is about 20× faster than on float64 on this kind of machine), with a bound on the deviation.
  :meth:`SineTerrain.sample_clearance` uses it only to classify sample points whose clearance
  exceeds the bound; the others are recomputed with :func:`height`, so the cost is the one the
  double-precision terrain gives.

With the error bound, :meth:`SineTerrain.under_length` is the certified clearance of U12
(:mod:`.certified`); without it (the search's totals), the same algorithm runs compiled, with the
same results: coarse to fine in one call per batch (:mod:`.sine_coarse`: every
:data:`COARSE_STRIDE`-th sample decides the intervals between them that U12's certificate can
settle, clear or surely below, and only the samples of the others are evaluated and walked; its
clearances are float64 ones by :mod:`.sine_fast` within a bound of about 1e-10), or, for a
subclass with its own sampling and at stride 1, the plain pass over every sample
(:mod:`.sine_kernel`) from :meth:`SineTerrain.sample_clearance`.
"""

from __future__ import annotations

import importlib

import numpy as np

from metaswarm.base.errors import ConfigError

from .certified import MAX_SEGMENT_SAMPLES, checked_step, unsampled_message
from .interface import Terrain, runs_own

_F32 = np.float32
_EPS32 = float(np.finfo(np.float32).eps)  # 2**-23


def height(x, y, a: float = 0.2, b: float = 0.1) -> np.ndarray:
    """Terrain altitude ``z(x, y)`` of Eq. (1) in double precision (U1: ``a = 0.2``, ``b = 0.1``)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    r = np.hypot(x, y)
    z = np.cos(a * r)                                    # (full broadcast shape first)
    z += np.sin(x * 0.2 + 1)
    z += np.sin(y * 0.2)
    z += np.sin(b * r)
    return z


def height_f32(x: np.ndarray, y: np.ndarray, a: float, b: float) -> np.ndarray:
    """Eq. (1) in single precision, for float32 arrays ``x`` and ``y``, which it overwrites
    (they serve as scratch space). Returns a new float32 array.

    See :func:`fast_error_bound` for how far this is from :func:`height`.
    """
    r = x * x
    r += y * y
    np.sqrt(r, out=r)
    x *= _F32(0.2)
    x += _F32(1.0)
    z = np.sin(x)
    y *= _F32(0.2)
    z += np.sin(y, out=y)
    np.multiply(r, _F32(a), out=x)
    z += np.cos(x, out=x)
    r *= _F32(b)
    z += np.sin(r, out=r)
    return z


def fast_error_bound(x_max: float, y_max: float, z_max: float, a: float, b: float) -> float:
    """An upper bound of ``|g32 − g|`` for the clearance ``g = z − height(x, y)`` of a point
    ``(x, y, z)`` with ``|x| <= x_max``, ``|y| <= y_max``, ``|z| <= z_max``, when the point itself
    was formed in single precision (``x0 + k·dx`` with at most six float32 roundings of
    quantities up to ``2·max``) and the terrain evaluated by :func:`height_f32`.

    Terms, each in units of ``eps32 = 2**-23``: position errors ``6·max`` per coordinate, turned
    into terrain errors by the Lipschitz constants ``0.2 + |a| + |b|`` of Eq. (1) in x and y;
    each sine argument ``v`` off by ``3·(|v| + 1)`` more; 2 ulp per sine; ``6`` for the three
    additions of values up to 4; ``|z| + 4`` for the final subtraction. The result is four times
    their sum, a generous margin.
    """
    r_max = float(np.hypot(x_max, y_max))
    slope = 0.2 + abs(a) + abs(b)
    position = 6 * (x_max + y_max) * slope + 6 * z_max
    args = (x_max / 5 + 1, y_max / 5, abs(a) * r_max, abs(b) * r_max)
    terrain = sum(3 * (v + 1) + 2 for v in args) + 6
    return 4.0 * _EPS32 * (position + terrain + z_max + 4)



class SineTerrain(Terrain):
    """The terrain of Eq. (1): ``sin(x/5 + 1) + sin(y/5) + cos(a·r) + sin(b·r)``, ``r = |(x, y)|``
    (U1: ``a = 0.2``, ``b = 0.1``).

    Curvature bound (U12). Along a horizontal line ``(x, y) = p + t·e`` with ``|e| = 1``:

    - ``sin(x/5 + 1)`` and ``sin(y/5)`` have second derivatives ``−e_x²/25·sin(·)`` and
      ``−e_y²/25·sin(·)``, together ``>= −(e_x² + e_y²)/25 = −1/25``;
    - ``r(t) = |p + t·e|`` has ``r' = cos φ`` and ``r'' = sin²φ / r >= 0`` (``φ`` the angle
      between ``e`` and the radius), so ``d²/dt² cos(a·r) = −a²r'²cos(a·r) − a·r''·sin(a·r)``.
      The first part is ``>= −a²``; the second is not bounded as ``r → 0`` — but there ``cos``
      is smooth in ``(x, y)`` itself: ``cos(a·r)`` is an even analytic function of ``r``, with
      Hessian eigenvalues ``−a·sin(a·r)/r`` (tangential) and ``−a²cos(a·r)`` (radial), both
      ``>= −a²`` since ``|sin(u)/u| <= 1``. Hence ``>= −a²`` along every line.
    - ``sin(b·r)`` has Hessian eigenvalues ``b·cos(b·r)/r`` (tangential) and ``−b²sin(b·r)``
      (radial). The radial one is ``>= −b²``; the tangential one is ``>= −b/r`` when
      ``cos(b·r) < 0``, i.e. for ``b·r > π/2``, where ``b/r < 2b²/π < b²``. So ``>= −b²``
      everywhere (at ``r = 0`` the function has a cone point with positive curvature only:
      ``sin(b·r) ≈ b·r`` is convex along every line).

    Together ``H = 1/25 + a² + b²`` (``0.09`` for U1's values), for ``b >= 0`` (the scenario
    requires it: with ``b < 0`` the cone at the origin is concave and no bound exists).

    Upper bound, per segment (:meth:`segment_curvature_bounds`): the same eigenvalues are
    ``<= 1/25``, ``<= a²`` and ``<= max(b², b/ρ)``, with ``ρ`` the distance of the segment's
    horizontal line from the origin (the cone point); ``inf`` when the line passes through it.
    """

    def __init__(self, a: float = 0.2, b: float = 0.1):
        self.a, self.b = float(a), float(b)

    def __repr__(self) -> str:
        return f"SineTerrain(a={self.a!r}, b={self.b!r})"

    def __eq__(self, other) -> bool:
        return isinstance(other, SineTerrain) and (self.a, self.b) == (other.a, other.b)

    def __hash__(self) -> int:
        return hash((SineTerrain, self.a, self.b))

    def height(self, x, y) -> np.ndarray:
        return height(x, y, self.a, self.b)

    @property
    def curvature_bound(self) -> float:
        return 1 / 25 + self.a * self.a + self.b * self.b

    def segment_curvature_bounds(self, starts, ends) -> tuple[np.ndarray, np.ndarray]:
        k = starts.shape[0]
        dx, dy = ends[:, 0] - starts[:, 0], ends[:, 1] - starts[:, 1]
        h = np.hypot(dx, dy)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # b/rho beyond the floats: inf, as meant
            rho = np.where(h > 0, np.abs(starts[:, 0] * dy - starts[:, 1] * dx) / h, np.hypot(starts[:, 0], starts[:, 1]))
            cone = np.where(rho > 0, self.b / rho, np.inf) if self.b else np.zeros(k)
        upper = 1 / 25 + self.a * self.a + np.maximum(self.b * self.b, cone)
        return np.full(k, self.curvature_bound), upper

    def under_length(self, starts, ends, step, *, exclude_start=None, exclude_end=None,
                     tolerance: float = 1e-9, with_error: bool = True, vectors=None):
        """As :meth:`Terrain.under_length`; without the error bound (the search's totals-only
        path) compiled, with the same lengths and verdicts: coarse to fine
        (:func:`.sine_coarse.under_lengths`) where it applies (:meth:`_coarse_applies`), else the
        plain pass of :func:`.sine_kernel.under_lengths` over every sample, block by block."""
        if with_error:
            return super().under_length(starts, ends, step, exclude_start=exclude_start, exclude_end=exclude_end,
                                        tolerance=tolerance, with_error=True)
        starts = np.ascontiguousarray(starts, dtype=float)
        if vectors is None:
            D = ends - starts
            vectors = D, np.sqrt(np.einsum("kc,kc->k", D, D))
        k = starts.shape[0]
        no = np.zeros(k, dtype=bool) if exclude_start is None or exclude_end is None else None
        exclude_start = no if exclude_start is None else np.asarray(exclude_start, dtype=bool)
        exclude_end = no if exclude_end is None else np.asarray(exclude_end, dtype=bool)
        if not (starts.ndim == 2 and starts.shape[1] == 3 and vectors[0].shape == starts.shape
                and vectors[1].shape == exclude_start.shape == exclude_end.shape == (k,)):
            # the compiled passes index these arrays unchecked
            raise ConfigError(f"under_length: expected starts and ends (k, 3) and exclusions (k,), got starts "
                              f"{starts.shape}, vectors {vectors[0].shape} and {vectors[1].shape}, exclusions "
                              f"{exclude_start.shape} and {exclude_end.shape}")
        step = checked_step(step)
        unsampled = _compiled("sine_kernel").first_unsampled(vectors[1], step, MAX_SEGMENT_SAMPLES)
        if unsampled >= 0:
            raise ConfigError(unsampled_message(vectors[1], unsampled, step))
        if self._coarse_applies():
            D, L = vectors
            return _compiled("sine_coarse").under_lengths(
                starts, np.ascontiguousarray(D, dtype=float), np.ascontiguousarray(L, dtype=float), step,
                exclude_start, exclude_end, float(tolerance), float(self.curvature_bound), self.a, self.b,
                COARSE_STRIDE, COARSE_BLOCK), None
        steps, counts, pieces = _compiled("sine_kernel").segment_pieces(*vectors, step)
        blocks = sample_blocks(counts)
        if len(blocks) == 1 and runs_own(self, _OWN_SAMPLING):
            # one block: the plain pass, without slicing every argument
            fast, error = self._blocks_clearance(starts, steps, counts, blocks)
            return self._plain(starts, steps, counts, pieces, fast, error, exclude_start, exclude_end, tolerance), None
        under = np.empty(k)
        for lo, hi in blocks:  # the result of a segment does not depend on its block's error
            fast, error = self.sample_clearance(starts[lo:hi], steps[lo:hi], counts[lo:hi])
            under[lo:hi] = self._plain(starts[lo:hi], steps[lo:hi], counts[lo:hi], pieces[lo:hi], fast, error,
                                       exclude_start[lo:hi], exclude_end[lo:hi], tolerance)
        return under, None

    def crossing_clearance(self, points, exact, excluded, tolerance):
        """As :meth:`Terrain.crossing_clearance`: the fast clearance (:func:`.sine_fast.fast_clearance`)
        at an end whose sign it decides surely, as the compiled passes take it
        (:func:`.sine_fast.crossing_end`), so that ``terms()`` and ``total()`` give the same bits."""
        points = np.ascontiguousarray(points, dtype=float)
        return _compiled("sine_fast").crossing_clearances(
            points[:, 0].copy(), points[:, 1].copy(), points[:, 2].copy(), np.ascontiguousarray(exact, dtype=float),
            np.ascontiguousarray(excluded, dtype=bool), self.a, self.b, float(tolerance))

    def compiled_under_length(self) -> tuple[str, tuple] | None:
        """``("coarse", (curvature_bound, a, b, COARSE_STRIDE, COARSE_BLOCK))``, the arguments of
        the coarse-to-fine pass (:func:`.sine_coarse.under_lengths`) besides the segments, when
        the totals-only ``under_length`` is that pass (:meth:`_coarse_applies`, with ``under_length``
        not overridden or replaced either), else ``None`` (:meth:`.Terrain.compiled_under_length`)."""
        if not self._coarse_applies(_OWN):
            return None
        return "coarse", (float(self.curvature_bound), self.a, self.b, COARSE_STRIDE, COARSE_BLOCK)

    def _coarse_applies(self, own: dict | None = None) -> bool:
        """Whether the compiled ``under_length`` runs coarse to fine (:func:`.sine_coarse.under_lengths`):
        with :data:`COARSE_STRIDE` above 1 and this class's own sampling and curvature bounds
        (which the coarse pass assumes), and its own methods ``own`` besides if given."""
        return COARSE_STRIDE > 1 and runs_own(self, _OWN_PASSES if own is None else own)

    def _plain(self, starts, steps, counts, pieces, fast, error, exclude_start, exclude_end, tolerance):
        """The plain pass over every piece (:func:`.sine_kernel.under_lengths`) from the clearances
        ``fast`` of all samples, within ``error``."""
        return _compiled("sine_kernel").under_lengths(starts, steps, counts, pieces, fast, float(error), exclude_start,
                                                      exclude_end, float(tolerance), float(self.curvature_bound),
                                                      self.a, self.b)

    def sample_clearance(self, starts, steps, counts) -> tuple[np.ndarray, float]:
        """Clearance of all samples in single precision (:func:`height_f32`), with the bound
        of :func:`fast_error_bound` for points formed as ``start + i·step`` in float32; in
        double precision (error 0) for coordinates too large for that to help.

        The samples are formed and evaluated in blocks of whole segments of about
        :data:`SAMPLE_BLOCK` samples, so that the scratch arrays of :func:`height_f32` stay in
        the processor's cache whatever the batch size: the time per sample then does not grow
        with the number of samples of a call. Every value is computed elementwise, and the bound
        from the largest coordinates of the whole batch, so the blocks change no bit of the result.
        """
        return self._blocks_clearance(starts, steps, counts, sample_blocks(counts))

    def _blocks_clearance(self, starts, steps, counts, blocks: list[tuple[int, int]]) -> tuple[np.ndarray, float]:
        """:meth:`sample_clearance` over the given :func:`sample_blocks` of the segments (those of
        one block of :meth:`under_length`: no need to find them again)."""
        sample_points32 = _compiled("sine_kernel").sample_points32
        # below _FLOAT32_REACH nothing overflows float32 (|x|² < 1e12): no np.errstate needed here
        if len(blocks) == 1:  # one block: its reach is the batch's (a maximum with zeros changes no bit)
            x, y, z, part = sample_points32(starts, steps, counts)
            reach = part.tolist()
            if not (reach[0] < _FLOAT32_REACH and reach[1] < _FLOAT32_REACH and reach[2] < _FLOAT32_REACH):
                with np.errstate(over="ignore", invalid="ignore"):
                    return super().sample_clearance(starts, steps, counts)
            z -= height_f32(x, y, self.a, self.b)
            return z, fast_error_bound(*reach, self.a, self.b)
        fast = np.empty(int(counts.sum()) + counts.shape[0], dtype=np.float32)
        reach = np.zeros(3, dtype=np.float32)
        o = 0
        for lo, hi in blocks:
            x, y, z, part = sample_points32(starts[lo:hi], steps[lo:hi], counts[lo:hi])
            if not part.max() < _FLOAT32_REACH:            # (also when it overflowed)
                with np.errstate(over="ignore", invalid="ignore"):
                    return super().sample_clearance(starts, steps, counts)
            np.maximum(reach, part, out=reach)
            np.subtract(z, height_f32(x, y, self.a, self.b), out=fast[o:o + z.shape[0]])
            o += z.shape[0]
        return fast, fast_error_bound(*reach.tolist(), self.a, self.b)


_compiled_modules: dict = {}


#: :class:`SineTerrain`'s own methods that its compiled passes stand in for (:func:`.interface.runs_own`):
#: the sampling; the sampling and the curvature bounds the coarse pass assumes; those and ``under_length``
_OWN_SAMPLING = {"sample_clearance": SineTerrain.__dict__["sample_clearance"]}
_OWN_PASSES = {**_OWN_SAMPLING, "segment_curvature_bounds": SineTerrain.__dict__["segment_curvature_bounds"]}
_OWN = {**_OWN_PASSES, "under_length": SineTerrain.__dict__["under_length"]}


def _compiled(name: str):
    """The compiled module ``name`` of this package (``sine_kernel``, ``sine_coarse``), imported on
    first use (numba loads only when a cost is computed; then a dictionary look-up per call
    instead of an import statement)."""
    module = _compiled_modules.get(name)
    if module is None:
        module = _compiled_modules[name] = importlib.import_module(f".{name}", __package__)
    return module


#: Samples per block of :meth:`SineTerrain.sample_clearance` and of the compiled ``under_length``: the
#: five float32 scratch arrays of a block (640 KiB) fit in a core's level-2 cache (1 MiB here).
SAMPLE_BLOCK = 1 << 15


def sample_blocks(counts: np.ndarray, block: int | None = None) -> list[tuple[int, int]]:
    """Ranges ``[lo, hi)`` of whole segments (segment ``j`` has ``counts[j] + 1`` samples), in
    order: each as many segments as hold at most ``block`` (default :data:`SAMPLE_BLOCK`) samples,
    and at least one."""
    block = SAMPLE_BLOCK if block is None else block
    k = counts.shape[0]
    if k == 0 or int(counts.sum()) + k <= block:  # the last of the ends below, without the cumulative sum
        return [(0, k)]
    ends = np.cumsum(counts + 1)
    blocks, lo = [], 0
    while lo < k:
        before = int(ends[lo - 1]) if lo else 0
        hi = min(max(int(np.searchsorted(ends, before + block, side="right")), lo + 1), k)
        blocks.append((lo, hi))
        lo = hi
    return blocks


#: Stride of the coarse samples of the compiled ``under_length`` (every ``COARSE_STRIDE``-th sample of a
#: segment and its last one decide the intervals between them when they can; 1: the plain pass).
COARSE_STRIDE = 4
#: Coarse samples per block of segments of the coarse pass (the float64 arrays of a block stay in the
#: level-2 cache and below the size that the allocator maps anew at every call).
COARSE_BLOCK = 1 << 14

#: Beyond this many map units from the origin, samples are evaluated in double precision.
_FLOAT32_REACH = 1e6
