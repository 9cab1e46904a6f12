"""One sweep of stochastic ranking (C8), compiled: :meth:`.methods.StochasticRankingRule.order`.

The odd–even transposition sweep of Runarsson & Yao's ranking compares every adjacent pair of
the current order, first the pairs starting at even positions, then those at odd ones. Written
with numpy, a sweep of ``n`` rows is some forty array calls on arrays of ``n/2`` values, and a
ranking is up to ``n`` sweeps; here a sweep is one loop. The draws are the caller's (one
``rng.random(n − 1)`` per sweep, the values the numpy form drew pair by pair, in the same
order), so the order and the generator's state are the same bit for bit.

Compiled with numba on first use and cached on disk (``cache=True``); imported only when a run
ranks with stochastic ranking.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True)
def sweep(index, costs, violation, draws, probability):
    """One sweep over ``index`` (the order so far, changed in place): for the pairs at even
    positions, then at odd ones, compare by cost if both rows are feasible or ``draws[d] <
    probability`` (``d`` counting the pairs in that order), else by violation, and swap a pair
    whose left row compares worse. Returns whether anything was swapped."""
    n = index.shape[0]
    swapped = False
    d = 0
    for parity in range(2):
        for i in range(parity, n - 1, 2):
            a = index[i]
            b = index[i + 1]
            if (violation[a] <= 0 and violation[b] <= 0) or draws[d] < probability:
                swap = costs[a] > costs[b]
            else:
                swap = violation[a] > violation[b]
            d += 1
            if swap:
                index[i] = b
                index[i + 1] = a
                swapped = True
    return swapped
