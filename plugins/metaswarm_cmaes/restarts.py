"""The stopping criteria that end a local CMA-ES run, on which IPOP restarts it with a larger
population (Auger & Hansen 2005; Hansen 2009, "Benchmarking a BI-population CMA-ES on the
BBOB-2009 function testbed"), as pycma 4.6's ``_CMAStopDict`` reads them, with its defaults.

:func:`should_restart` reads the current state; :func:`stagnated` (``tolstagnation``) and
:func:`mean_stalled` (``tolxstagnation``) read what :class:`~metaswarm_cmaes.operators.CmaRestart`
keeps of the run's history. Arrays and tuples in, values out, as in :mod:`metaswarm_cmaes.kernels`.
"""

from __future__ import annotations

import math

import numpy as np


def is_flat(costs: np.ndarray) -> bool:
    """The best cost equals the 75th-percentile one (pycma's flat-fitness test)."""
    ranked = np.sort(costs)
    return bool(ranked.size > 1 and ranked[0] >= ranked[int(0.75 * ranked.size)])


def history_length(d: int, lam: int) -> int:
    """How many recent best costs the ``tolfun`` and ``tolfunhist`` criteria look at:
    ``⌊10 + 30 d/λ⌋`` generations (pycma's ``fit.hist``)."""
    return int(10 + 30 * d / lam)


def should_restart(
    costs: np.ndarray, recent_best: tuple[float, ...], mean, sigma: float, sigma0: float, C, B, D, p_c,
    generation: int, flat_generations: int, *, tol_fun: float, tol_fun_hist: float, tol_x: float,
    max_condition: float, tol_flat: int, tol_fac_up_x: float = math.inf, tol_up_sigma: float = math.inf,
    tol_x_sigma0: float = 0.0,
) -> str | None:
    """The stopping criteria of a CMA-ES run that IPOP restarts on, read from the current state
    (Hansen 2009, "Benchmarking a BI-population CMA-ES on the BBOB-2009 function testbed";
    pycma 4's ``_CMAStopDict`` and defaults): the name of the first one met, or ``None``.
    ``recent_best`` ends with this generation's best cost.

    ``tolfun``: the current costs and the recent best costs (the last :func:`history_length`
    generations, however many there are yet) within ``tol_fun``; ``tolfunhist``: at least 10
    recent best costs, within ``tol_fun_hist``; ``tolflatfitness``: more than ``tol_flat``
    generations in a row with a flat ranking (:func:`is_flat`);
    ``tolx``: every step ``σ·max(√C_ii, |p_c,i|)`` below ``tol_x`` (in the problem's units, as
    pycma's) or below ``tol_x_sigma0 · σ₀`` (0: not relative to ``σ₀``); ``tolfacupx``: a
    coordinate's standard deviation ``σ √C_ii`` above ``tol_fac_up_x · σ₀`` (diverging);
    ``tolupsigma``: ``σ / (σ₀ max √eig(C)) > tol_up_sigma`` (``σ`` creeps up while ``C`` shrinks);
    ``conditioncov``: condition number of ``C`` above ``max_condition``;
    ``noeffectaxis``/``noeffectcoord``: a step of ``0.1 σ`` along a principal axis / ``0.2 σ``
    along a coordinate leaves the mean unchanged. The history criteria ``tolstagnation`` and
    ``tolxstagnation`` are :func:`stagnated` and :func:`mean_stalled`.
    """
    finite = costs[np.isfinite(costs)]
    if finite.size == 0:
        return None
    d = mean.shape[0]
    recent = recent_best[-history_length(d, costs.shape[0]):]
    if recent:
        spread = max(max(recent), finite.max()) - min(min(recent), finite.min())
        if spread < tol_fun:
            return "tolfun"
        if len(recent) >= 10 and max(recent) - min(recent) < tol_fun_hist:
            return "tolfunhist"
    if flat_generations > tol_flat:
        return "tolflatfitness"
    deviations = sigma * np.sqrt(np.maximum(np.diag(C), 0.0))
    if np.all(np.maximum(deviations, sigma * np.abs(p_c)) < max(tol_x, tol_x_sigma0 * sigma0)):
        return "tolx"
    if np.any(deviations > tol_fac_up_x * sigma0):
        return "tolfacupx"
    with np.errstate(divide="ignore", over="ignore"):
        if sigma / (sigma0 * D.max()) > tol_up_sigma:
            return "tolupsigma"
    if (D.max() / D.min()) ** 2 > max_condition:
        return "conditioncov"
    axis = generation % d
    if np.all(mean == mean + 0.1 * sigma * D[axis] * B[:, axis]):
        return "noeffectaxis"
    if np.any(mean == mean + 0.2 * sigma * np.sqrt(np.diag(C))):
        return "noeffectcoord"
    return None


#: pycma records the best and the median cost of every 5th generation for ``tolstagnation``,
#: and keeps at most 20,000 of each.
STAGNATION_RECORD_EVERY = 5
STAGNATION_RECORD_LENGTH = 20_000


def stagnation_window(d: int, lam: int, factor: float) -> float:
    """The generations without improvement ``tolstagnation`` waits for: ``factor`` times pycma's
    default ``⌊100 + 100 d^1.5/λ⌋`` (0 turns the criterion off)."""
    return factor * int(100 + 100 * d**1.5 / lam)


def record_costs(history: tuple[float, ...], value: float, generation: int) -> tuple[float, ...]:
    """``history`` (oldest first) with ``value`` appended if ``generation`` is one that
    pycma records (every :data:`STAGNATION_RECORD_EVERY`-th), at most
    :data:`STAGNATION_RECORD_LENGTH` long."""
    if generation % STAGNATION_RECORD_EVERY:
        return history
    return (history + (float(value),))[-STAGNATION_RECORD_LENGTH:]


def stagnated(best_history: tuple[float, ...], median_history: tuple[float, ...], generation: int, since_best: int,
              lam: int, d: int, window: float) -> bool:
    """pycma's ``tolstagnation``: no improvement of the median and the best cost over the last
    part of the run.

    ``best_history``, ``median_history``: the recorded best and median costs (oldest first,
    :func:`record_costs`); ``since_best``: generations since the run's best cost was found;
    ``window``: :func:`stagnation_window`. With ``n`` records and ``l = ⌊max(window/10, n/10)⌋``
    (20 % of the run's history, as Hansen 2009's criterion; ``l ≤ generation``), true when
    the run is past ``d (5 + 100/λ)`` generations, its best is more than ``window/2``
    generations old, ``n > 100`` and ``2l < n``, and the medians of the newest ``l`` records
    are no lower than those of the ``l`` before them, for the median costs and for the best.
    """
    n = len(best_history)
    span = max(window / 10, n / 10)
    if window <= 0 or span > generation:
        return False
    span = int(span)
    if not (generation > d * (5 + 100 / lam) and since_best > window / 2 and n > 100 and 2 * span < n):
        return False
    best_history, median_history = np.asarray(best_history, dtype=float), np.asarray(median_history, dtype=float)
    return bool(np.median(median_history[n - span:]) >= np.median(median_history[n - 2 * span:n - span])
                and np.median(best_history[n - span:]) >= np.median(best_history[n - 2 * span:n - span]))


#: pycma's ``tolxstagnation`` window: ``20 + 0.1 g`` generations after ``g`` of the run.
MEAN_STALL_OFFSET = 20
MEAN_STALL_FRACTION = 0.1


def mean_stalled(anchor: np.ndarray, anchor_generation: int, mean: np.ndarray, generation: int,
                 tolerance: float) -> tuple[np.ndarray, int, bool]:
    """pycma's ``tolxstagnation``: the mean has stayed within a tiny distance of a point
    (``anchor``, where it was in generation ``anchor_generation``) for more than
    ``20 + 0.1 g`` generations.

    The distance allowed is ``tolerance · √max(1, (g − g_anchor)/(20 + 0.1 g))``; a mean farther
    away becomes the new anchor. Returns the anchor, its generation and whether the run has
    stalled. ``tolerance = 0`` turns the criterion off (the anchor follows the mean).
    """
    threshold = MEAN_STALL_OFFSET + MEAN_STALL_FRACTION * generation
    allowed = tolerance * math.sqrt(max(1.0, (generation - anchor_generation) / threshold))
    with np.errstate(over="ignore", invalid="ignore"):
        moved = not float(np.linalg.norm(anchor - mean)) <= allowed
    if tolerance <= 0 or moved:
        anchor, anchor_generation = np.array(mean, dtype=float, copy=True), generation
    return anchor, anchor_generation, tolerance > 0 and generation - anchor_generation > threshold
