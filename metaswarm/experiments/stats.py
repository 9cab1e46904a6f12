"""Statistics of final costs and feasible shares that do not overclaim.

Summaries; the Wilcoxon rank-sum (Mann–Whitney U) test, exact for the sample sizes of an
experiment (the normal approximation calls 3 runs against 3 significant at p = 0.0495 where the
exact p is 0.10); Holm's correction; the Vargha–Delaney effect size (``vd_a12``) beside every p;
Fisher's exact test and Wilson intervals for shares of feasible runs; the Friedman test over the
problems of a section with the Nemenyi critical difference of its average ranks.
"""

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


#: Largest sample for which the rank-sum test is computed exactly (scipy's ``method="exact"``);
#: larger samples use the normal approximation with continuity correction.
EXACT_UP_TO = 50


def _comparable(a: Sequence[float], b: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The samples with non-finite costs (runs that found no valid solution) set above every finite one."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    big = np.nanmax(np.abs(np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)], [1.0]]))) * 10 + 1
    return np.where(np.isfinite(a), a, big), np.where(np.isfinite(b), b, big)


def rank_sum(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Wilcoxon rank-sum (Mann–Whitney U) p-value of samples ``a`` and ``b``.

    Exact (scipy ``mannwhitneyu(method="exact")``) while both samples have at most
    :data:`EXACT_UP_TO` runs, else the normal approximation. NaN if either sample has fewer than
    2 runs; 1.0 if every value is the same. Non-finite costs rank as worst.
    """
    from scipy.stats import mannwhitneyu

    if len(a) < 2 or len(b) < 2:
        return math.nan
    a, b = _comparable(a, b)
    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0
    method = "exact" if max(a.size, b.size) <= EXACT_UP_TO else "asymptotic"
    return float(mannwhitneyu(a, b, alternative="two-sided", method=method).pvalue)


def smallest_rank_sum_p(n_a: int, n_b: int) -> float:
    """The smallest two-sided p the exact rank-sum test can give samples of ``n_a`` and ``n_b``
    runs (no ties, every run of one sample below every run of the other): ``2 / C(n_a + n_b, n_a)``.
    NaN when a sample has fewer than 2 runs (:func:`rank_sum` does not test it). Above
    :data:`EXACT_UP_TO` runs the approximation can go lower still; the bound is then far below
    any significance level anyway."""
    if n_a < 2 or n_b < 2:
        return math.nan
    return min(1.0, 2.0 / math.comb(n_a + n_b, n_a))


def vd_a12(a: Sequence[float], b: Sequence[float]) -> float:
    """Vargha–Delaney effect size: the probability that a run of ``a`` ends lower (better) than
    a run of ``b``, ties counting half. 0.5: no effect; 1: every run of ``a`` beats every run of
    ``b``. Non-finite costs rank as worst; NaN if either sample is empty.

    Conventional thresholds (Vargha & Delaney 2000) for ``|vd_a12 − 0.5|``: 0.06 small, 0.14
    medium, 0.21 large.
    """
    if len(a) == 0 or len(b) == 0:
        return math.nan
    a, b = _comparable(a, b)
    less = (a[:, None] < b[None, :]).sum()
    ties = (a[:, None] == b[None, :]).sum()
    return float((less + 0.5 * ties) / (a.size * b.size))


def effect_words(a: float) -> str:
    """``negligible``, ``small``, ``medium`` or ``large`` for a Vargha–Delaney A12 (Vargha & Delaney's thresholds)."""
    if math.isnan(a):
        return "–"
    d = abs(a - 0.5)
    return "negligible" if d < 0.06 else "small" if d < 0.14 else "medium" if d < 0.21 else "large"


def fisher_share(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided Fisher exact p-value of ``k1`` of ``n1`` against ``k2`` of ``n2`` (NaN if a sample is empty)."""
    from scipy.stats import fisher_exact

    if n1 == 0 or n2 == 0:
        return math.nan
    return float(fisher_exact([[k1, n1 - k1], [k2, n2 - k2]]).pvalue)


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of the share ``k / n`` (NaNs if ``n = 0``)."""
    from scipy.stats import norm

    if n == 0:
        return math.nan, math.nan
    z = float(norm.ppf(0.5 + confidence / 2))
    phat = k / n
    centre = (phat + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(phat * (1 - phat) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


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


def friedman(tables: Mapping[str, Mapping[str, float]], alpha: float = 0.05) -> dict | None:
    """Friedman test of the labels over the tables (problems as blocks, lower is better), with
    the Nemenyi critical difference of the average ranks (Demšar 2006).

    Returns ``{"labels", "average_ranks", "statistic", "p", "cd", "problems"}``, or ``None``
    when it cannot be computed (fewer than 3 labels common to every table, or fewer than 2
    tables). Two labels whose average ranks differ by more than ``cd`` differ at level ``alpha``.
    """
    from scipy.stats import friedmanchisquare, studentized_range

    if len(tables) < 2:
        return None
    common = set.intersection(*(set(t) for t in tables.values()))
    labels = [k for k in next(iter(tables.values())) if k in common]
    k, n = len(labels), len(tables)
    if k < 3:
        return None
    data = [[table[label] if math.isfinite(table[label]) else math.inf for table in tables.values()] for label in labels]
    avg = average_ranks({name: {label: table[label] for label in labels} for name, table in tables.items()})
    try:
        stat, p = friedmanchisquare(*data)
    except ValueError:
        stat, p = math.nan, math.nan
    q = float(studentized_range.ppf(1 - alpha, k, np.inf)) / math.sqrt(2)
    cd = q * math.sqrt(k * (k + 1) / (6 * n))
    return {"labels": labels, "average_ranks": avg, "statistic": float(stat), "p": float(p), "cd": cd, "problems": n,
            "alpha": alpha}
