"""Statistics of final costs: summaries, Wilcoxon rank-sum against the best, Holm, average ranks."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np


def summarize(values: Sequence[float]) -> dict[str, float]:
    """n, mean, std (ddof 1), median, best (min), worst (max) of the finite values; ``n_invalid``."""
    v = np.asarray(values, dtype=float)
    finite = v[np.isfinite(v)]
    n = int(finite.size)
    out = {"n": n, "n_invalid": int(v.size - n)}
    if n == 0:
        out.update(mean=math.nan, std=math.nan, median=math.nan, best=math.nan, worst=math.nan)
        return out
    out.update(
        mean=float(finite.mean()),
        std=float(finite.std(ddof=1)) if n > 1 else math.nan,
        median=float(np.median(finite)),
        best=float(finite.min()),
        worst=float(finite.max()),
    )
    return out


def rank_sum(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Wilcoxon rank-sum p-value of samples ``a`` and ``b`` (NaN if either has < 2 runs).

    Non-finite costs (runs that found no valid solution) rank as worst.
    """
    from scipy.stats import ranksums

    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.size < 2 or b.size < 2:
        return math.nan
    big = np.nanmax(np.abs(np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)], [1.0]]))) * 10 + 1
    a = np.where(np.isfinite(a), a, big)
    b = np.where(np.isfinite(b), b, big)
    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0
    return float(ranksums(a, b).pvalue)


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm–Bonferroni adjusted p-values (NaN entries stay NaN and do not count)."""
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, math.nan)
    idx = np.flatnonzero(np.isfinite(p))
    m = idx.size
    running = 0.0
    for rank, i in enumerate(idx[np.argsort(p[idx], kind="stable")]):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out.tolist()


def ranks(values: Mapping[str, float]) -> dict[str, float]:
    """Rank 1 = lowest value; ties share the average rank; NaN ranks last."""
    from scipy.stats import rankdata

    labels = list(values)
    v = np.asarray([values[k] for k in labels], dtype=float)
    v = np.where(np.isfinite(v), v, np.inf)
    return dict(zip(labels, (float(r) for r in rankdata(v, method="average"))))


def average_ranks(tables: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    """Average rank of each label over tables (e.g. problem → algorithm → mean cost).

    Only labels present in every table take part.
    """
    if not tables:
        return {}
    common = set.intersection(*(set(t) for t in tables.values()))
    order = [k for k in next(iter(tables.values())) if k in common]
    total = dict.fromkeys(order, 0.0)
    for table in tables.values():
        r = ranks({k: table[k] for k in order})
        for k in order:
            total[k] += r[k]
    return {k: total[k] / len(tables) for k in order}
