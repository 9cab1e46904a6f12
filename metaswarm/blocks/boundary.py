"""Boundary handling: bring positions that left the box back into it (spec A2, A19b, A19c).

Every named algorithm takes ``boundary = "random_reinit" | "clip" | "reflect"`` (random
re-initialisation by default, A2 revised) and ``boundary_velocity = "keep" | "zero" |
"reverse"``; in a composed pipeline, put one of these operators after each step that moves
positions. Each operator takes ``velocity``: what happens to the velocity ``V`` of a component
it moved (A19c): ``keep`` it, set it to ``zero``, or ``reverse`` it.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm.base.params import Params
from metaswarm.base.errors import ConfigError
from metaswarm.core.operator import Operator

#: What a boundary operator does to the velocity of a component it moved (spec A19c).
VelocityReset = Literal["keep", "zero", "reverse"]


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


def reset_velocity(V: np.ndarray, moved: np.ndarray, velocity: str) -> np.ndarray:
    """``V`` with the components where ``moved`` is true set to zero (``"zero"``) or negated
    (``"reverse"``); ``"keep"`` returns ``V`` itself (spec A19c)."""
    if velocity == "keep":
        return V
    return np.where(moved, 0.0 if velocity == "zero" else -V, V)


class BoundaryParams(Params):
    velocity: VelocityReset = Field(
        "keep", description="velocity of a component the operator moved: keep, zero or reverse (A19c)"
    )


class _Boundary(Operator):
    """Base of the boundary operators: ``bounded(X, ctx)`` plus the velocity reset (A19c).

    With ``velocity`` other than ``keep``, and velocities in the state, every component whose
    position the operator changed gets its velocity set to zero or reversed.
    """

    Params = BoundaryParams
    provides = ("X", "V")
    keeps_in_bounds = True

    def bounded(self, X: np.ndarray, ctx) -> np.ndarray:
        raise NotImplementedError

    def step(self, state, ctx):
        X = self.bounded(state.X, ctx)
        if self.params.velocity == "keep" or "V" not in state:
            return {"X": X}
        return {"X": X, "V": reset_velocity(state.V, X != state.X, self.params.velocity)}


class Clip(_Boundary):
    """Clip positions to the box (spec A2: the first reading, kept in the ``literal`` reading set)."""

    name = "clip"
    description = "clip positions to the bounds (A2)"
    deterministic = True

    def bounded(self, X, ctx):
        return clip_kernel(X, ctx.lower, ctx.upper)


class Reflect(_Boundary):
    """Mirror out-of-box components at the bound they crossed (see :func:`reflect_kernel`)."""

    name = "reflect"
    description = "mirror positions that left the box back into it"
    deterministic = True

    def bounded(self, X, ctx):
        return reflect_kernel(X, ctx.lower, ctx.upper)


class RandomReinit(_Boundary):
    """Redraw out-of-box components uniformly in the box (see :func:`reinit_kernel`; spec A2
    revised, the default boundary handling).

    A full ``(n, d)`` uniform draw is made every call, so the random stream does not depend on
    how many components left the box.
    """

    name = "random_reinit"
    description = "redraw components that left the box uniformly inside it (A2, default boundary handling)"

    def bounded(self, X, ctx):
        return reinit_kernel(X, ctx.lower, ctx.upper, ctx.rng.random(X.shape))


BOUNDARY_HANDLERS: dict[str, type[Operator]] = {c.name: c for c in (RandomReinit, Clip, Reflect)}


def boundary_operator(name: str, velocity: str = "keep") -> Operator:
    """The boundary operator called ``name`` (``random_reinit``, ``clip`` or ``reflect``), with
    its velocity reset ``velocity`` (``keep``, ``zero`` or ``reverse``)."""
    try:
        cls = BOUNDARY_HANDLERS[name]
    except KeyError:
        raise ConfigError(
            f"boundary = {name!r} is invalid: choose one of {', '.join(BOUNDARY_HANDLERS)}"
        ) from None
    return cls(velocity=velocity)
