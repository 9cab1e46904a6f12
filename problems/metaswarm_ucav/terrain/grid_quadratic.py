"""The share of a cell piece below a gridded terrain, compiled: the measure of
``{s ∈ [0, 1] : c2 s² + c1 s + c0 < 0}`` for the clearance quadratic of one piece
(:func:`negative_measure`, the operations of :func:`.grid_kernel._negative_measure` for one
piece, so the same bits), and a certificate that spares the roots where that measure is 0.0
(:func:`surely_not_negative`). Inlined into the walk of :mod:`.grid_walk`; compiled with numba on
first use and cached on disk (``cache=True``), with numpy's error model.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def negative_measure(c2, c1, c0):
    """Measure of ``{s ∈ [0, 1] : c2 s² + c1 s + c0 < 0}`` (:func:`.grid_kernel._negative_measure`)."""
    disc = c1 * c1 - 4.0 * c2 * c0
    real = disc >= 0
    root = math.sqrt(disc) if real else 0.0
    q = -0.5 * (c1 + math.copysign(root, c1))
    if c2 != 0:
        r1 = q / c2
    elif c1 != 0:
        r1 = -c0 / c1
    else:
        r1 = 0.0
    r2 = c0 / q if q != 0 else r1
    r1 = min(max(r1, 0.0), 1.0) if real and math.isfinite(r1) else 0.0
    r2 = min(max(r2, 0.0), 1.0) if real and math.isfinite(r2) else 0.0
    lo = min(r1, r2)
    hi = max(r1, r2)
    out = 0.0
    m = 0.5 * (0.0 + lo)
    out += lo - 0.0 if (c2 * m + c1) * m + c0 < 0 else 0.0
    m = 0.5 * (lo + hi)
    out += hi - lo if (c2 * m + c1) * m + c0 < 0 else 0.0
    m = 0.5 * (hi + 1.0)
    out += 1.0 - hi if (c2 * m + c1) * m + c0 < 0 else 0.0
    return out


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def surely_not_negative(c2, c1, c0):
    """Whether ``(c2·m + c1)·m + c0``, rounded as :func:`negative_measure` evaluates it at the
    middle of each of its intervals, is ≥ 0 at every ``m ∈ [0, 1]``: then that measure is exactly
    0.0 whatever its roots, and they need not be solved.

    Certified by a margin: on ``[0, 1]`` the exact quadratic is
    ``(1 − m)·c0 + m·(c2 + c1 + c0) − c2·m·(1 − m) ≥ min(c0, c2 + c1 + c0) − max(c2, 0)/4``; that
    bound, computed in floating point, is off by less than ``4u·S`` and the rounded evaluation at
    ``m`` by at most ``γ4·S`` (``u = 2⁻⁵³``, ``S = |c2| + |c1| + |c0|``, Horner's error bound for
    ``|m| ≤ 1``), both far below the required ``10⁻¹²·S``; the absolute ``10⁻³⁰⁰`` covers
    underflow and ``S < 10³⁰⁰`` keeps every step finite (NaN coefficients fail both tests)."""
    size = abs(c2) + abs(c1) + abs(c0)
    lowest = min(c0, (c2 + c1) + c0) - 0.25 * max(c2, 0.0)
    return size < 1e300 and lowest > 1e-12 * size + 1e-300


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def share_below(c2, c1, c0):
    """:func:`negative_measure`, the same value bit for bit, with no roots solved when
    :func:`surely_not_negative` certifies it is 0.0."""
    if surely_not_negative(c2, c1, c0):
        return 0.0
    return negative_measure(c2, c1, c0)
