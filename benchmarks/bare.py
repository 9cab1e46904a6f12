"""Hand-written numpy loops of PSO, DE, PIO and PPPIO: the reference the framework is timed against.

Each loop is the whole algorithm in one function, with no framework: no state object, no
operators, no engine. It makes the same numpy calls and the same random draws, in the same
order, as the algorithm registered under the same name with its default hyperparameters
and the ``literal`` reading set (one ``rand`` per pigeon, ``clip`` boundary handling: the
first readings, A2, A3), so a run with the same seed gives exactly the same best cost
(``tests/plugins/test_alg_bare.py`` checks this). That makes the timing ratio a measure of framework
overhead alone.

Every function has the signature ``loop(f, lower, upper, n, iterations, seed) -> (best_cost, best_x)``
where ``f`` maps ``(n, d)`` positions to ``n`` costs.
"""

from __future__ import annotations

import math

import numpy as np


def _init(rng, lower, span, n, velocities=True):
    X = lower + rng.random((n, lower.shape[0])) * span
    if not velocities:
        return X, None
    V = (2.0 * rng.random(X.shape) - 1.0) * (0.1 * span)
    return X, V


def pso(f, lower, upper, n, iterations, seed, w=0.7298, c1=1.49618, c2=1.49618, vmax=0.2):
    rng = np.random.default_rng(seed)
    span = upper - lower
    X, V = _init(rng, lower, span, n)
    cost = f(X)
    i = cost.argmin()
    best, g = cost[i], X[i].copy()
    P, P_cost = X.copy(), cost.copy()
    vm = vmax * span
    for _ in range(iterations):
        r1 = rng.random(X.shape)
        r2 = rng.random(X.shape)
        V = w * V + c1 * r1 * (P - X) + c2 * r2 * (g - X)
        V = np.clip(V, -vm, vm)
        X = np.clip(X + V, lower, upper)
        cost = f(X)
        i = cost.argmin()
        if cost[i] < best:
            best, g = cost[i], X[i].copy()
        better = cost < P_cost
        P[better] = X[better]
        P_cost[better] = cost[better]
    return float(best), g


def de(f, lower, upper, n, iterations, seed, F=0.5, CR=0.9):
    rng = np.random.default_rng(seed)
    span = upper - lower
    d = lower.shape[0]
    X, _ = _init(rng, lower, span, n, velocities=False)
    cost = f(X)
    i = cost.argmin()
    best, g = cost[i], X[i].copy()
    rows = np.arange(n)
    scale = np.array([[n - 1], [n - 2], [n - 3], [d]])
    for _ in range(iterations):
        k = (rng.random((4, n)) * scale).astype(np.intp)
        np.minimum(k, scale - 1, out=k)
        # r1, r2, r3 distinct and != i: skip the taken indices in ascending order
        r1 = k[0] + (k[0] >= rows)
        lo, hi = np.minimum(rows, r1), np.maximum(rows, r1)
        r2 = k[1] + (k[1] >= lo)
        r2 += r2 >= hi
        taken = np.sort(np.stack((rows, r1, r2)), axis=0)
        r3 = k[2] + (k[2] >= taken[0])
        r3 += r3 >= taken[1]
        r3 += r3 >= taken[2]
        u = rng.random((n, d))
        donor = X[r1] + F * (X[r2] - X[r3])
        take = u < CR
        take[np.arange(n), k[3]] = True
        trial = np.clip(np.where(take, donor, X), lower, upper)
        trial_cost = f(trial)
        i = trial_cost.argmin()
        if trial_cost[i] < best:
            best, g = trial_cost[i], trial[i].copy()
        keep = trial_cost <= cost
        X = np.where(keep[:, None], trial, X)
        cost = np.where(keep, trial_cost, cost)
    return float(best), g


def _weights(cost):
    fmin = cost[cost.argmin()]
    if fmin == math.inf:
        return np.ones_like(cost)
    return 1.0 / ((cost - fmin if fmin < 0 else cost) + 1e-12)


def pio(f, lower, upper, n, iterations, seed, R=0.2, map_compass_share=0.75):
    rng = np.random.default_rng(seed)
    span = upper - lower
    X, V = _init(rng, lower, span, n)
    cost = f(X)
    i = cost.argmin()
    best, g = cost[i], X[i].copy()
    nc1 = max(1, round(map_compass_share * iterations))
    for t in range(1, iterations + 1):
        if t <= nc1:
            r = rng.random((X.shape[0], 1))
            V = V * math.exp(-R * t) + r * (g - X)
            X = np.clip(X + V, lower, upper)
        else:
            keep = np.argsort(cost, kind="stable")[: max(1, (X.shape[0] + 1) // 2)]
            X, cost, V = X[keep], cost[keep], V[keep]
            w = _weights(cost)
            x_c = (w @ X) / w.sum()
            r = rng.random((keep.shape[0], 1))
            X = np.clip(X + r * (x_c - X), lower, upper)
        cost = f(X)
        i = cost.argmin()
        if cost[i] < best:
            best, g = cost[i], X[i].copy()
    return float(best), g


def pppio(f, lower, upper, n, iterations, seed, R=0.2, c=0.5, s=0.2, rho=0.05):
    rng = np.random.default_rng(seed)
    span = upper - lower
    d = lower.shape[0]
    X, V = _init(rng, lower, span, n)
    cost = f(X)
    i = cost.argmin()
    best, g = cost[i], X[i].copy()
    k = max(1, min(n, math.ceil(c * n - 1e-9)))
    rho_span = rho * span
    for t in range(1, iterations + 1):
        tau = min(1.0, t / iterations)
        # map and compass
        r = rng.random((n, 1))
        V = V * math.exp(-R * t) + r * (g - X)
        X = np.clip(X + V, lower, upper)
        cost = f(X)
        i = cost.argmin()
        if cost[i] < best:
            best, g = cost[i], X[i].copy()
        # parallel landmark
        top = np.argsort(cost)[:k]
        w = _weights(cost[top])
        x_c = (w @ X[top]) / w.sum()
        omega = s + (1.0 - s) * tau
        r = rng.random((n, 1))
        X = np.clip(X + (r * omega) * (x_c - X), lower, upper)
        cost = f(X)
        i = cost.argmin()
        if cost[i] < best:
            best, g = cost[i], X[i].copy()
        # predator-prey
        u = 2.0 * rng.random(d) - 1.0
        worst = int(cost.argmax())
        p = X[worst] + (1.0 - tau) * rho_span * u
        D = X - p
        push = np.exp(-np.abs(D) / span)
        push *= rho_span
        X_new = X + np.sign(D) * push
        X_new[worst] = p
        X = np.clip(X_new, lower, upper)
        cost = f(X)
        i = cost.argmin()
        if cost[i] < best:
            best, g = cost[i], X[i].copy()
    return float(best), g


LOOPS = {"pso": pso, "de": de, "pio": pio, "pppio": pppio}
