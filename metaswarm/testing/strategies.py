"""Hypothesis strategies for metaswarm: bounds, populations, swarm states, benchmark problems.

>>> from hypothesis import given
>>> from metaswarm.testing.strategies import boxes
>>> @given(boxes())
... def test_bounds(box):
...     lower, upper = box
...     assert (lower < upper).all()
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from metaswarm.core.state import RunContext, SwarmState

finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def boxes(draw, min_dim: int = 1, max_dim: int = 8):
    """``(lower, upper)`` arrays with ``lower < upper``, widths from 1e-3 to 1e3."""
    d = draw(st.integers(min_dim, max_dim))
    lower = np.array(draw(st.lists(st.floats(-1e3, 1e3, **finite), min_size=d, max_size=d)))
    width = np.array(draw(st.lists(st.floats(1e-3, 1e3, **finite), min_size=d, max_size=d)))
    return lower, lower + width


@st.composite
def populations(draw, lower, upper, min_size: int = 1, max_size: int = 20):
    """A population ``(n, d)`` inside the box ``[lower, upper]``."""
    n = draw(st.integers(min_size, max_size))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    return lower + rng.random((n, lower.shape[0])) * (upper - lower)


@st.composite
def swarm_states(draw, min_size: int = 1, max_size: int = 20, max_dim: int = 8, cost=None):
    """``(state, ctx)``: an evaluated swarm with velocities, bests and a seeded context.

    ``cost`` maps ``X`` to costs (default: sphere around the box centre).
    """
    lower, upper = draw(boxes(max_dim=max_dim))
    X = draw(populations(lower, upper, min_size, max_size))
    seed = draw(st.integers(0, 2**32 - 1))
    ctx = RunContext(lower, upper, np.random.default_rng(seed), planned_iterations=draw(st.integers(1, 500)))
    centre = 0.5 * (lower + upper)
    costs = cost(X) if cost is not None else np.sum(((X - centre) / (upper - lower)) ** 2, axis=1)
    V = (2 * ctx.rng.random(X.shape) - 1) * 0.1 * ctx.span
    i = int(np.argmin(costs))
    t = draw(st.integers(1, ctx.planned_iterations))
    state = SwarmState(X=X, V=V, costs=costs, best_x=X[i].copy(), best_cost=float(costs[i]), iteration=t, evaluations=t * X.shape[0])
    return state, ctx


def benchmark_problems(names=None, max_dim: int = 10):
    """Registered benchmark problems (from the installed plugins) with random dimensions."""
    from metaswarm.registry import get_registry

    registry = get_registry()
    default = ["sphere", "ellipsoid", "rosenbrock", "rastrigin", "ackley", "griewank", "schwefel", "levy", "zakharov", "styblinski_tang"]
    names = [n for n in (names or default) if n in registry.problems]
    return st.builds(
        lambda name, dim: registry.make_problem(name, dim=dim),
        st.sampled_from(names),
        st.integers(1, max_dim),
    )
