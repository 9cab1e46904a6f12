"""Boundary handling: bring positions that left the box back into it (spec A2).

Every named algorithm takes ``boundary = "clip" | "reflect" | "random_reinit"``; in a composed
pipeline, put one of these operators after each step that moves positions.
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError
from .operator import Operator


def clip_kernel(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Components beyond a bound are set to that bound.

    ``minimum(maximum(·))`` rather than ``np.clip``: the same result, a third less overhead on
    the small arrays of a swarm.
    """
    out = np.maximum(X, lower)
    return np.minimum(out, upper, out=out)


def reflect_kernel(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Components beyond a bound are mirrored at it, repeatedly, so any distance lands inside.

    ``y = (x − lb) mod 2·span``; ``x' = lb + span − |y − span|``; inside points are unchanged.
    """
    span = upper - lower
    y = np.mod(X - lower, 2.0 * span)
    out = lower + span - np.abs(y - span)
    return np.where((X >= lower) & (X <= upper), X, out)


def reinit_kernel(X: np.ndarray, lower: np.ndarray, upper: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Components beyond a bound are redrawn uniformly in the box (``u`` ~ U(0, 1), shape of ``X``)."""
    return np.where((X < lower) | (X > upper), lower + u * (upper - lower), X)


class Clip(Operator):
    """Clip positions to the box (spec A2, the default boundary handling)."""

    name = "clip"
    description = "clip positions to the bounds (A2, default boundary handling)"
    keeps_in_bounds = True
    deterministic = True

    def step(self, state, ctx):
        return {"X": clip_kernel(state.X, ctx.lower, ctx.upper)}


class Reflect(Operator):
    """Mirror out-of-box components at the bound they crossed (see :func:`reflect_kernel`)."""

    name = "reflect"
    description = "mirror positions that left the box back into it"
    keeps_in_bounds = True
    deterministic = True

    def step(self, state, ctx):
        return {"X": reflect_kernel(state.X, ctx.lower, ctx.upper)}


class RandomReinit(Operator):
    """Redraw out-of-box components uniformly in the box (see :func:`reinit_kernel`).

    A full ``(n, d)`` uniform draw is made every call, so the random stream does not depend on
    how many components left the box.
    """

    name = "random_reinit"
    description = "redraw components that left the box uniformly inside it"
    keeps_in_bounds = True

    def step(self, state, ctx):
        u = ctx.rng.random(state.X.shape)
        return {"X": reinit_kernel(state.X, ctx.lower, ctx.upper, u)}


BOUNDARY_HANDLERS: dict[str, type[Operator]] = {c.name: c for c in (Clip, Reflect, RandomReinit)}


def boundary_operator(name: str) -> Operator:
    """The boundary operator called ``name`` (``clip``, ``reflect`` or ``random_reinit``)."""
    try:
        return BOUNDARY_HANDLERS[name]()
    except KeyError:
        raise ConfigError(
            f"boundary = {name!r} is invalid: choose one of {', '.join(BOUNDARY_HANDLERS)}"
        ) from None
