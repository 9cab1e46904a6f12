"""The terrain of Eq. (1) and the altitude limits derived from it (spec U1, U7).

``z(x, y) = sin(x/5 + 1) + sin(y/5) + cos(a·r) + sin(b·r)`` with ``r = sqrt(x² + y²)``.

Two evaluations are provided:

- :func:`height`: double precision; used for ``Z_min``/``Z_max``, for raising the endpoints
  (U2), for figures, and as the reference.
- :func:`height_f32` with :func:`fast_error_bound`: single precision (``numpy.sin`` on float32
  is about 20× faster than on float64 on this kind of machine), with a bound on the deviation.
  The collision check (:mod:`.cost`) uses it only to classify sample points whose clearance
  exceeds the bound, and recomputes the others with :func:`height`, so the cost is the one the
  double-precision terrain gives.
"""

from __future__ import annotations

import numpy as np

_F32 = np.float32
_EPS32 = float(np.finfo(np.float32).eps)  # 2**-23


def height(x, y, a: float = 0.2, b: float = 0.1) -> np.ndarray:
    """Terrain altitude ``z(x, y)`` of Eq. (1) in double precision (U1: ``a = 0.2``, ``b = 0.1``)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    r = np.sqrt(x * x + y * y)
    return np.sin(x / 5 + 1) + np.sin(y / 5) + np.cos(a * r) + np.sin(b * r)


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


def grid_axis(lo: float, hi: float, step: float) -> np.ndarray:
    """Grid ``lo, lo + step, …`` that includes both ends ``lo`` and ``hi`` (U13)."""
    n = int(np.floor((hi - lo) / step + 1e-9))
    axis = lo + step * np.arange(n + 1)
    if hi - axis[-1] > 1e-9 * max(1.0, abs(hi)):
        axis = np.append(axis, hi)
    else:
        axis[-1] = hi
    return axis


def altitude_limits(a: float, b: float, x_range, y_range, grid_step: float, margin: float) -> tuple[float, float]:
    """``(Z_min, Z_max)``: terrain minimum and maximum on the grid over the map, minus/plus ``margin`` (U7)."""
    from metaswarm.limits import check_memory

    nx, ny = ((float(r[1]) - float(r[0])) / grid_step + 2 for r in (x_range, y_range))
    check_memory(3 * 8 * nx * ny, f"the terrain grid at grid_step = {grid_step:g} ({nx:,.0f} × {ny:,.0f} points)")
    gx = grid_axis(float(x_range[0]), float(x_range[1]), grid_step)
    gy = grid_axis(float(y_range[0]), float(y_range[1]), grid_step)
    z = height(gx[:, None], gy[None, :], a, b)
    return float(z.min()) - margin, float(z.max()) + margin
