"""pycma (``cma``), the reference implementation, run the way ``cmaes`` runs: the check of
this plugin against it (tests, ``benchmarks/bench_cmaes.py``, ``docs/cmaes.md``).

Both start from a mean uniform in the inner 80 % of the box with ``σ₀ = 0.2 × width``, restart
IPOP-style (``λ`` doubled) until the target or the FE budget, and count a runtime as the FEs
spent by the end of the generation that reached the target. pycma runs in the same box
(``bounds``, with its ``BoundTransform`` by default, or ``BoundPenalty``), or unbounded.
"""

from __future__ import annotations

import math
import warnings

import numpy as np


def pycma_runtime(problem, target: float, budget: int, seed: int, *, initial_sigma: float = 0.2,
                  init_margin: float = 0.1, population_increase: float = 2.0,
                  bounds: str | None = "transform") -> tuple[int, bool]:
    """``(FEs, reached)`` of IPOP pycma on ``problem`` (a metaswarm :class:`~metaswarm.Problem`).

    ``bounds``: pycma gets the problem's box with its boundary handler ``BoundTransform``
    (``"transform"``) or ``BoundPenalty`` (``"penalty"``), or no bounds (``None``; it then
    evaluates wherever it samples). ``problem.evaluate`` gets each generation as one batch.
    Needs ``pip install cma``.
    """
    import cma

    handlers = {"transform": "BoundTransform", "penalty": "BoundPenalty", None: None}
    if bounds not in handlers:
        raise ValueError(f"bounds = {bounds!r} is invalid: choose 'transform', 'penalty' or None")

    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(problem.lower), np.asarray(problem.upper)
    span = upper - lower
    d = lower.shape[0]
    lam = 4 + int(3 * math.log(d))
    used = 0
    while used < budget:
        x0 = lower + init_margin * span + rng.random(d) * (1 - 2 * init_margin) * span
        options = {"popsize": lam, "verbose": -9, "seed": int(rng.integers(1, 2**31 - 1)),
                   "maxfevals": budget - used, "ftarget": target}
        if bounds is not None:
            options["bounds"] = [lower.tolist(), upper.tolist()]
            options["BoundaryHandler"] = getattr(cma, handlers[bounds])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            es = cma.CMAEvolutionStrategy(x0, float(initial_sigma * span.mean()), options)
            while not es.stop():
                X = np.asarray(es.ask())
                k = min(len(X), budget - used)
                f = problem.evaluate(X[:k])
                used += k
                if f.min() <= target:
                    return used, True
                if used >= budget:
                    return used, False
                es.tell(list(X), f.tolist())
        lam = math.ceil(lam * population_increase)
    return used, False
