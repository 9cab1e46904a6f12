"""Standard benchmark problems as a metaswarm plugin.

``sphere``, ``ellipsoid``, ``rosenbrock``, ``rastrigin``, ``ackley``, ``griewank``,
``schwefel`` (2.26), ``levy``, ``zakharov``, ``styblinski_tang``: any dimension (``dim``,
default 30), standard bounds, known optima, and an optional shift of the optimum.
"""

from __future__ import annotations

from functools import partial

import numpy as np
from pydantic import Field, model_validator

from metaswarm.base.params import Params
from metaswarm import Problem, ProblemEntry, hookimpl

from .functions import CATALOGUE


class BenchmarkParams(Params):
    """Parameters of every benchmark problem."""

    dim: int = Field(30, ge=1, le=100_000, description="dimension d")
    shift: float | list[float] | None = Field(
        None, description="move the optimum by this vector (or scalar in every dimension)"
    )
    shift_seed: int | None = Field(
        None, ge=0, description="move the optimum to a random point of the inner 80% of the box, from this seed"
    )

    @model_validator(mode="after")
    def _one_shift(self):
        if self.shift is not None and self.shift_seed is not None:
            raise ValueError("give either shift or shift_seed, not both")
        if isinstance(self.shift, list) and len(self.shift) != self.dim:
            raise ValueError(f"shift has {len(self.shift)} entries but dim = {self.dim}")
        return self


class BenchmarkProblem(Problem):
    """A test function over its standard box, with the optimum optionally moved by ``s``.

    Shifted, the function is evaluated at ``z = clip(x − s, lb, ub)``: the optimum moves by
    ``s`` and the function keeps the values of its own box (Schwefel 2.26, for one, has lower
    values than its optimum outside it).
    """

    def __init__(self, name: str, params: BenchmarkParams):
        fn, lo, hi, x_opt, f_opt, description = CATALOGUE[name]
        d = params.dim
        shift = np.zeros(d)
        if params.shift is not None:
            shift = np.broadcast_to(np.asarray(params.shift, dtype=float), (d,)).copy()
        elif params.shift_seed is not None:
            # salted, so that the shift is not the random stream of a run seeded with the same number
            rng = np.random.default_rng(np.random.SeedSequence(params.shift_seed, spawn_key=(0x5817F7,)))
            target = lo + (0.1 + 0.8 * rng.random(d)) * (hi - lo)
            shift = target - x_opt
        optimum_x = np.full(d, x_opt) + shift
        if np.any(optimum_x < lo) or np.any(optimum_x > hi):
            from metaswarm import ConfigError

            raise ConfigError(f"problem '{name}': shift moves the optimum out of the bounds [{lo}, {hi}]")
        super().__init__(
            np.full(d, lo), np.full(d, hi), name=name, description=description,
            optimum_cost=f_opt(d), optimum_x=optimum_x,
        )
        self.function = fn
        self.shift = shift if np.any(shift) else None

    def evaluate(self, X):
        if self.shift is not None:
            X = np.minimum(np.maximum(X - self.shift, self.lower), self.upper)
        return self.function(X)


def _build(name: str, params: BenchmarkParams) -> BenchmarkProblem:
    return BenchmarkProblem(name, params)


@hookimpl
def metaswarm_problems():
    return [
        ProblemEntry(name, partial(_build, name), BenchmarkParams, f"{entry[5]} (default d = 30)")
        for name, entry in CATALOGUE.items()
    ]

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "problems": {
        'sphere': 'sum of squares; unimodal, separable (default d = 30)',
        'ellipsoid': 'axis-parallel hyper-ellipsoid sum i*x_i^2; unimodal (default d = 30)',
        'rosenbrock': "Rosenbrock's valley; unimodal for d <= 3, curved (default d = 30)",
        'rastrigin': 'Rastrigin; highly multimodal, separable (default d = 30)',
        'ackley': 'Ackley; multimodal with a deep central funnel (default d = 30)',
        'griewank': 'Griewank; multimodal, non-separable product term (default d = 30)',
        'schwefel': 'Schwefel 2.26; deceptive, optimum near a corner (default d = 30)',
        'levy': 'Levy; multimodal (default d = 30)',
        'zakharov': 'Zakharov; unimodal, non-separable (default d = 30)',
        'styblinski_tang': 'Styblinski-Tang; multimodal, minimum -39.16617*d (default d = 30)',
    },
}
