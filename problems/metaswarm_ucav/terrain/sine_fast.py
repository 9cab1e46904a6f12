"""Eq. (1) in double precision by a polynomial sine the compiler vectorises, with a bound of its error.

The coarse-to-fine ``L_under`` (:mod:`.sine_coarse`) needs, at every sample it looks at, a value
of the clearance ``g = z − height(x, y)`` that it can trust to within a known bound: it decides
with it only what it decides surely, and computes the lengths from the exact clearances of
:func:`.sine_kernel._clearance` (libm's ``hypot``, ``sin`` and ``cos``, the bits of
:func:`.sine.height`). libm's functions are scalar calls; :func:`fast_clearance` uses only
arithmetic and a square root, so that a loop over samples compiles to vector instructions
(eight lanes of float64 with AVX-512), and is within :func:`float64_error_bound` (about 1e-10
for the map of the bundled cases) of the exact clearance at the same point.

:func:`fast_sin` reduces its argument by whole turns (Cody–Waite: ``k = round(v/2π)``,
``r = (v − k·P1) − k·P2`` with ``P1`` the first 31 bits of ``2π``, so that ``k·P1`` and
``v − k·P1`` are exact for ``|k| < 2²²``) and evaluates the Taylor polynomial of ``sin`` of
degree 21 on ``|r| <= π`` by Horner's rule in fused multiply-adds (:func:`fused_multiply_add`,
one rounding a step): its remainder is at most ``π²³/23! < 1.1e-11``, its rounding some
``1e-13`` (:data:`SIN_ERROR` bounds both with room). ``cos(u)`` is ``sin(u + π/2)``. No other
product is fused with a sum, and the compiler fuses none at its choice (no ``fastmath``): every
value is the same bits in the vectorised loop (:func:`fast_clearances`), in scalar code
(:func:`crossing_end`) and on every processor.

Compiled with numba on first use and cached on disk (``cache=True``), as :mod:`.sine_kernel`.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from math import factorial

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic

_TWO_PI_DIGITS = "6.28318530717958647692528676655900576839433879875021164194988918461563281257241799725606965068"


def _two_pi_split() -> tuple[float, float]:
    """``(P1, P2)``: ``P1`` the double ``2π`` cut to 31 significant bits, ``P2`` the double nearest ``2π − P1``."""
    mantissa, exponent = math.frexp(2 * math.pi)
    p1 = math.ldexp(math.floor(math.ldexp(mantissa, 31)), exponent - 31)
    with localcontext() as context:
        context.prec = 80
        p2 = float(Decimal(_TWO_PI_DIGITS) - Decimal(p1))
    return p1, p2


TWO_PI_HIGH, TWO_PI_LOW = _two_pi_split()
_INV_TWO_PI = 1.0 / (2.0 * math.pi)
_HALF_PI = 0.5 * math.pi
#: Adding and subtracting ``1.5·2⁵²`` rounds a double below ``2⁵¹`` in magnitude to the nearest integer.
_ROUND = 6755399441055744.0
#: Taylor coefficients of ``sin``: ``(−1)^i / (2i + 1)!``, ``i = 0 … 10``.
_S0, _S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8, _S9, _S10 = ((-1) ** i / factorial(2 * i + 1) for i in range(11))
#: Largest argument :func:`fast_sin` takes: ``|k| <= 2²⁴/2π + 1 < 2²²``, so ``k·P1`` is exact.
ARGUMENT_LIMIT = float(2**24)
#: Unit roundoff of float64.
UNIT = 2.0**-53
#: A bound of ``|fast_sin(v) − sin(v)|`` for ``|v| <= ARGUMENT_LIMIT``: the Taylor remainder
#: ``(π + 1e-15)²³/23!`` (1.05e-11), the reduction (under 1e-15) and the rounding of the
#: polynomial (under ``25·u·sinh(π)``, 3.2e-14), with room.
SIN_ERROR = 2e-11


@intrinsic
def fused_multiply_add(typingctx, x, y, z):
    """``x·y + z`` rounded once (LLVM's ``llvm.fma``: one instruction where the processor has it, a
    correctly rounded library call where not), so the same bits on every processor, in a loop the
    compiler vectorises and in scalar code alike."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, sig, args):
        double = ir.DoubleType()
        fma = builder.module.declare_intrinsic("llvm.fma", [double], ir.FunctionType(double, [double] * 3))
        return builder.call(fma, args)

    return signature, codegen


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def fast_sin(v):
    """``sin(v)`` within :data:`SIN_ERROR` for ``|v| <= ARGUMENT_LIMIT``, by arithmetic only (module docstring)."""
    k = (v * _INV_TWO_PI + _ROUND) - _ROUND
    r = (v - k * TWO_PI_HIGH) - k * TWO_PI_LOW
    s = r * r
    p = fused_multiply_add(_S10, s, _S9)
    p = fused_multiply_add(p, s, _S8)
    p = fused_multiply_add(p, s, _S7)
    p = fused_multiply_add(p, s, _S6)
    p = fused_multiply_add(p, s, _S5)
    p = fused_multiply_add(p, s, _S4)
    p = fused_multiply_add(p, s, _S3)
    p = fused_multiply_add(p, s, _S2)
    p = fused_multiply_add(p, s, _S1)
    p = fused_multiply_add(p, s, _S0)
    return p * r


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def fast_clearance(x, y, z, a, b):
    """``z − height(x, y)`` of Eq. (1) by :func:`fast_sin`: the terms of :func:`.sine_kernel._clearance`
    in its order, ``hypot`` replaced by ``sqrt(x² + y²)`` and ``cos(u)`` by ``sin(u + π/2)``; within
    :func:`float64_error_bound` of it (before its tolerance), where the arguments are within
    :data:`ARGUMENT_LIMIT`."""
    r = math.sqrt(x * x + y * y)
    h = fast_sin(a * r + _HALF_PI)
    h += fast_sin(x * 0.2 + 1)
    h += fast_sin(y * 0.2)
    h += fast_sin(b * r)
    return z - h


@njit(cache=True, nogil=True, error_model="numpy")
def fast_clearances(x, y, z, a, b, out):
    """``out[i] = fast_clearance(x[i], y[i], z[i], a, b)`` for every ``i``: one loop the compiler
    vectorises. Its values are, bit for bit, the scalar :func:`fast_clearance` at each point on
    every processor (module docstring): the crossing shares that use them (:func:`crossing_end`)
    are the same in the compiled passes and in the general method (:func:`crossing_clearances`)."""
    for i in range(x.shape[0]):
        out[i] = fast_clearance(x[i], y[i], z[i], a, b)


@njit(cache=True, nogil=True, inline="always")
def _clearance_gap(x_max, y_max, z_max, a, b):
    """``(fast, exact, ok)``: the first two parts of :func:`float64_error_bound` (its docstring) for
    points within ``x_max, y_max, z_max``, and whether every argument of a sine is within
    :data:`ARGUMENT_LIMIT` (false for NaN)."""
    r = math.sqrt(x_max * x_max + y_max * y_max)
    arguments = max(0.2 * x_max + 1.0, 0.2 * y_max, abs(a) * r + 2.0, abs(b) * r)
    aa, bb = abs(a), abs(b)
    fast = 4.0 * (SIN_ERROR + 2.0 * UNIT) + UNIT * (9.0 * aa * r + 4.0 + 8.0 * bb * r + 0.6 * (x_max + y_max) + 2.0
                                                + 24.0 + 2.0 * (z_max + 4.0))
    exact = UNIT * (9.0 * aa * r + 8.0 * bb * r + 0.4 * x_max + 0.4 * y_max + 2.0 * z_max + 44.0)
    return fast, exact, arguments <= ARGUMENT_LIMIT


@njit(cache=True, nogil=True, inline="always")
def point_gap(x, y, z, a, b):
    """A bound of ``|fast_clearance(x, y, z) − exact clearance|`` at one point (before the exact
    clearance's tolerance): twice the first two parts of :func:`float64_error_bound` at
    ``|x|, |y|, |z|`` (the room the batch bound has), ``inf`` where the fast sine does not apply."""
    fast, exact, ok = _clearance_gap(abs(x), abs(y), abs(z), a, b)
    return 2.0 * (fast + exact) if ok else math.inf


@njit(cache=True, nogil=True, inline="always")
def crossing_end(fast, x, y, z, a, b, tolerance, excluded):
    """The clearance an end ``(x, y, z)`` of a crossing piece (one end below the terrain) takes in
    U12's share, if its fast value ``fast`` (:func:`fast_clearance` there) may stand in for the
    exact one, else NaN (the caller then uses the exact clearance, clamped to ``>= 0`` at an
    excluded end).

    The fast value stands in where its sign is sure and the exact value is not one the tolerance
    rounds to 0: ``|fast| > point_gap + tolerance``. At an excluded end surely below, the clamped
    exact value is known without computing it: 0. The share then moves by at most
    ``point_gap / (|g0| + |g1|)`` of the piece (:func:`crossing_clearances`); which ends use the
    fast value depends on the point alone, not on the rest of the batch."""
    margin = point_gap(x, y, z, a, b) + tolerance
    if fast > margin:
        return fast
    if fast < -margin:
        return 0.0 if excluded else fast
    return math.nan


@njit(cache=True, nogil=True, error_model="numpy")
def crossing_clearances(x, y, z, exact, excluded, a, b, tolerance):
    """The general method's side of :func:`crossing_end` (:meth:`.SineTerrain.crossing_clearance`):
    at the ends ``(x[i], y[i], z[i])`` of crossing pieces with exact clearances ``exact[i]``
    (tolerance applied; clamped to ``>= 0`` where ``excluded[i]``), the values the compiled passes
    take for the shares, and a bound of each one's distance from ``exact[i]`` (0 where it is
    ``exact[i]``): ``(values, gaps)``."""
    n = x.shape[0]
    values = exact.copy()
    gaps = np.zeros(n)
    for i in range(n):
        v = crossing_end(fast_clearance(x[i], y[i], z[i], a, b), x[i], y[i], z[i], a, b, tolerance, excluded[i])
        if not math.isnan(v) and v != exact[i]:
            values[i] = v
            gaps[i] = point_gap(x[i], y[i], z[i], a, b)
    return values, gaps


@njit(cache=True, nogil=True)
def float64_error_bound(x_max, y_max, z_max, a, b):
    """A bound of the error of the clearances :mod:`.sine_coarse` decides from, for sample points
    ``(x, y, z)`` with ``|x| <= x_max``, ``|y| <= y_max``, ``|z| <= z_max`` formed as
    ``start + i·step`` in float64, and whether :func:`fast_clearance` applies: ``(bound, False)``
    where an argument of a sine can exceed :data:`ARGUMENT_LIMIT` (there the exact clearance
    stands in for the fast one, and the bound is that of the last two parts below).

    In units of ``u = 2⁻⁵³``, with ``R = √(x_max² + y_max²)``, the sum of:

    - :func:`fast_clearance` against the exact clearance at the same point: four sines, each
      within :data:`SIN_ERROR` of the true one and libm's within ``2u`` (one ulp); the radius
      (``sqrt`` of a rounded sum against ``hypot``) within ``5u·R``, so the arguments ``a·r``
      (with the ``π/2`` of the cosine) and ``b·r`` within ``u·(9|a|R + 4)`` and ``8u·|b|R``, and
      ``x·0.2 + 1``, ``y·0.2`` (the same operations) within ``u·(0.6·x_max + 2)`` and ``0.6u·y_max``; the three additions (values
      up to 4) ``2·3·4u``; the final subtraction ``2u·(z_max + 4)``;
    - the exact clearance against Eq. (1) at that point: the same terms for one evaluation,
      ``u·(9|a|R + 8|b|R + 0.4·x_max + 0.4·y_max + 2·z_max + 44)``;
    - the sample points off the segment's line (two roundings per coordinate, of the fast and
      of the exact samples): ``4u·((0.2 + |a| + |b|)·(x_max + y_max) + z_max)``.

    Twice that sum is returned: the second ``ε`` the coarse certificate adds to ``2ε`` covers it
    (:func:`.sine_coarse.under_lengths`)."""
    fast, exact, ok = _clearance_gap(x_max, y_max, z_max, a, b)
    position = 4.0 * UNIT * ((0.2 + abs(a) + abs(b)) * (x_max + y_max) + z_max)
    if not ok:
        return 2.0 * (exact + position), False
    return 2.0 * (fast + exact + position), True
