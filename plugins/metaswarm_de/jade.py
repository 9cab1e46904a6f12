"""JADE: adaptive differential evolution with an optional external archive (Zhang & Sanderson
2009, "JADE: Adaptive Differential Evolution With Optional External Archive", IEEE Trans.
Evol. Comput. 13(5):945–958).

DE/current-to-pbest/1/bin with per-individual ``F_i ~ Cauchy(μ_F, 0.1)`` and
``CR_i ~ N(μ_CR, 0.1)``; after selection, ``μ_CR`` moves to the arithmetic mean and ``μ_F`` to
the Lehmer mean of the successful values (rate ``c``); replaced parents go to the archive,
which ``x̃_r2`` may be drawn from. The parameter memory (``jade_mu_cr``, ``jade_mu_f``) and the
archive (``jade_archive`` with ``jade_archive_count`` valid rows) are state fields::

    jade = jade_trial → bound → EVALUATE → jade_selection
"""

from __future__ import annotations


import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.base.params import Params
from metaswarm.blocks.selection import greedy_take, survivors
from metaswarm.constraints.rule import row_violation
from metaswarm.blocks.swarm import SwarmParams


# ------------------------------------------------------------------------------------- kernels
def skip_taken(k: np.ndarray, taken: list[np.ndarray]) -> np.ndarray:
    """Map draws ``k`` in ``[0, m − len(taken))`` onto ``[0, m)`` minus the ``taken`` indices
    (distinct per column), by skipping them in ascending order: uniform over what is left."""
    out = k.copy()
    for t in np.sort(np.stack(taken), axis=0):
        out += out >= t
    return out


def jade_trial(X, costs, archive, n_archive: int, F, CR, p: float, u_pbest, u_r1, u_r2, u_cross, j_rand,
               lower, upper, midpoint: bool, ranked: np.ndarray | None = None):
    """Trial vectors of DE/current-to-pbest/1/bin (Eq. 6 of the paper) with binomial crossover.

    ``v_i = x_i + F_i (x_pbest − x_i) + F_i (x_r1 − x̃_r2)``: ``x_pbest`` uniform among the
    ``max(1, round(p n))`` best, ``r1 ≠ i`` from the population, ``x̃_r2`` from population ∪
    archive, ``≠ i, r1``. With ``midpoint``, a component beyond a bound is set halfway between
    the parent's and the bound (the paper's repair). ``u_*`` uniform draws, ``j_rand`` forced components.
    ``ranked``: the row indices best first, as the run's comparison rule orders them (C9);
    default: by cost, stable.
    """
    n, d = X.shape
    if ranked is None:
        ranked = np.argsort(costs, kind="stable")
    top = ranked[: max(1, int(round(p * n)))]
    pbest = top[np.minimum((u_pbest * top.size).astype(np.intp), top.size - 1)]
    i = np.arange(n)
    if n >= 2:
        r1 = skip_taken(np.minimum((u_r1 * (n - 1)).astype(np.intp), n - 2), [i])
    else:
        r1 = i
    pool = np.concatenate([X, archive[:n_archive]]) if n_archive else X
    m = pool.shape[0]
    if m >= 3 and n >= 2:
        r2 = skip_taken(np.minimum((u_r2 * (m - 2)).astype(np.intp), m - 3), [i, r1])
    else:
        r2 = np.minimum((u_r2 * m).astype(np.intp), m - 1)
    Fc = F[:, None]
    donor = X + Fc * (X[pbest] - X) + Fc * (X[r1] - pool[r2])
    take = u_cross < CR[:, None]
    take[i, j_rand] = True
    V = np.where(take, donor, X)
    if midpoint:
        V = np.where(V < lower, (lower + X) / 2, V)
        V = np.where(V > upper, (upper + X) / 2, V)
    return V


def cauchy_F(mu_f: float, n: int, rng) -> np.ndarray:
    """``F_i ~ Cauchy(μ_F, 0.1)``, redrawn where ``≤ 0``, truncated to 1 above 1 (Sec. III-D)."""
    F = mu_f + 0.1 * np.tan(np.pi * (rng.random(n) - 0.5))
    bad = F <= 0
    while bad.any():  # a vector redraw of the rejected ones; terminates with probability 1
        F[bad] = mu_f + 0.1 * np.tan(np.pi * (rng.random(int(bad.sum())) - 0.5))
        bad = F <= 0
    return np.minimum(F, 1.0)


def adapt(mu_cr: float, mu_f: float, CR: np.ndarray, F: np.ndarray, success: np.ndarray, c: float):
    """Parameter memory update (Eqs. 7–9): arithmetic mean of successful ``CR``, Lehmer mean of ``F``."""
    if not success.any():
        return mu_cr, mu_f
    s_cr, s_f = CR[success], F[success]
    mu_cr = (1 - c) * mu_cr + c * float(s_cr.mean())
    mu_f = (1 - c) * mu_f + c * float((s_f**2).sum() / s_f.sum())
    return mu_cr, mu_f


def update_archive(archive: np.ndarray, count: int, replaced: np.ndarray, u: np.ndarray):
    """Add the replaced parents; above the capacity, keep a uniformly random subset (Sec. III-B).

    ``u`` uniform draws, one per candidate row (archive ∪ replaced). Returns ``(archive, count)``
    with the same shape as the input archive.
    """
    capacity = archive.shape[0]
    if capacity == 0:
        return archive, 0
    pool = np.concatenate([archive[:count], replaced])
    if pool.shape[0] > capacity:
        pool = pool[np.argsort(u[: pool.shape[0]], kind="stable")[:capacity]]
    out = archive.copy()
    out[: pool.shape[0]] = pool
    return out, int(pool.shape[0])


# ------------------------------------------------------------------------------------- operators
class JadeTrialParams(Params):
    p: float = Field(0.05, gt=0, le=1, description="share of the best the pbest vector is drawn from (paper: 0.05)")
    archive_rate: float = Field(1.0, ge=0, le=10, description="archive capacity / population size (0: no archive)")
    midpoint_repair: bool = Field(True, description="components beyond a bound go halfway to the parent (the paper's rule)")


class JadeTrial(Operator):
    """JADE trial vectors with the per-individual ``F_i``, ``CR_i`` drawn from the memory.

    Keeps the parents (``parent_X``, ``parent_cost``, on a constrained run ``parent_violation``)
    and the drawn ``jade_F``, ``jade_CR`` for :class:`JadeSelection`. The p-best rows are the
    best by the run's comparison rule (C9). ``setup`` starts the memory at ``μ_CR = μ_F = 0.5`` and an empty archive.
    """

    name = "jade_trial"
    description = "JADE: DE/current-to-pbest/1/bin, F ~ Cauchy(mu_F, 0.1), CR ~ N(mu_CR, 0.1) (Zhang & Sanderson 2009)"
    Params = JadeTrialParams
    requires = ("jade_mu_cr", "jade_mu_f", "jade_archive", "jade_archive_count")
    provides = ("X", "parent_X", "parent_cost", "parent_violation", "jade_F", "jade_CR")
    setup_provides = ("jade_mu_cr", "jade_mu_f", "jade_archive", "jade_archive_count")
    per_individual = ("parent_X", "parent_cost", "parent_violation", "jade_F", "jade_CR")
    compares_rows = True

    def setup(self, state, ctx):
        if "jade_mu_cr" in state:
            return None
        capacity = int(round(self.params.archive_rate * state.X.shape[0]))
        return {"jade_mu_cr": 0.5, "jade_mu_f": 0.5, "jade_archive": np.zeros((capacity, ctx.dimension)),
                "jade_archive_count": 0}

    def step(self, state, ctx):
        X = state.X
        n, d = X.shape
        rng = ctx.rng
        F = cauchy_F(state.jade_mu_f, n, rng)
        CR = np.clip(state.jade_mu_cr + 0.1 * rng.standard_normal(n), 0.0, 1.0)
        u = rng.random((4, n))
        j_rand = np.minimum((u[3] * d).astype(np.intp), d - 1)
        violation = row_violation(state)
        ranked = ctx.rule.order(state.costs, violation, stable=True)
        V = jade_trial(X, state.costs, state.jade_archive, state.jade_archive_count, F, CR, self.params.p,
                       u[0], u[1], u[2], rng.random((n, d)), j_rand, ctx.lower, ctx.upper, self.params.midpoint_repair,
                       ranked)
        out = {"X": V, "parent_X": X, "parent_cost": state.costs, "jade_F": F, "jade_CR": CR}
        if violation is not None:
            out["parent_violation"] = violation
        return out


class JadeSelectionParams(Params):
    c: float = Field(0.1, gt=0, le=1, description="adaptation rate c of mu_CR and mu_F (paper: 0.1)")


class JadeSelection(Operator):
    """Selection (a trial replaces its parent only if strictly better by the run's comparison rule,
    C9), memory and archive update."""

    name = "jade_selection"
    description = "JADE: greedy selection, mu_CR/mu_F moved to the means of the successful values, archive update"
    Params = JadeSelectionParams
    requires = ("parent_X", "parent_cost", "jade_F", "jade_CR", "jade_mu_cr", "jade_mu_f", "jade_archive",
                "jade_archive_count")
    provides = ("X", "costs", "violation", "jade_mu_cr", "jade_mu_f", "jade_archive", "jade_archive_count")
    compares_rows = True

    def step(self, state, ctx):
        success = greedy_take(state, ctx, "keep_parent")
        kept = survivors(state, success)
        mu_cr, mu_f = adapt(state.jade_mu_cr, state.jade_mu_f, state.jade_CR, state.jade_F, success, self.params.c)
        replaced = state.parent_X[success]
        u = ctx.rng.random(state.jade_archive_count + replaced.shape[0])
        archive, count = update_archive(state.jade_archive, state.jade_archive_count, replaced, u)
        return {**kept, "jade_mu_cr": mu_cr, "jade_mu_f": mu_f, "jade_archive": archive, "jade_archive_count": count}


JADE_OPERATORS = (JadeTrial, JadeSelection)


# ------------------------------------------------------------------ the algorithm's parameters
class JadeParams(JadeTrialParams, JadeSelectionParams, SwarmParams):
    """JADE with archive, the paper's defaults: ``p = 0.05``, ``c = 0.1``, ``μ_CR = μ_F = 0.5`` at the start."""

    population_size: int = Field(100, ge=4, description="population size Np (the paper: 30 for d = 30, 100 for d = 100)")
