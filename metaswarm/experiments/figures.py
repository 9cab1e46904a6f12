"""Experiment figures that hold one cell's histories at a time.

:func:`convergence_band` reduces the runs of one cell to a median and interquartile band on a
grid; :func:`plot_bands` draws several cells' bands in the style of
:func:`metaswarm.plotting.plot_convergence` (which needs all Results of all cells at once).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..plotting import color_for

MAX_POINTS = 400


@dataclass
class Band:
    x: np.ndarray
    median: np.ndarray
    q1: np.ndarray
    q3: np.ndarray
    n: int


def convergence_band(histories: Sequence[tuple[np.ndarray, np.ndarray]]) -> Band:
    """Median and quartiles of best-so-far curves ``(x, best)`` on their union grid (≤ 400 points).

    Each curve is a step function: its value at ``g`` is the last entry at ``x <= g``.
    """
    xs = [np.asarray(x, dtype=float) for x, _ in histories]
    grid = np.unique(np.concatenate(xs))
    if grid.size > MAX_POINTS:
        grid = np.unique(np.concatenate([np.linspace(grid[0], grid[-1], MAX_POINTS), grid[-1:]]))
    curves = np.empty((len(histories), grid.size))
    for i, (x, (_, y)) in enumerate(zip(xs, histories)):
        idx = np.searchsorted(x, grid, side="right") - 1
        y = np.asarray(y, dtype=float)
        curves[i] = np.where(idx >= 0, y[np.clip(idx, 0, None)], np.nan)
    curves = np.where(np.isfinite(curves), curves, np.nan)
    with np.errstate(all="ignore"), _quiet():
        med = np.nanmedian(curves, axis=0)
        q1, q3 = np.nanpercentile(curves, [25, 75], axis=0)
    return Band(grid, med, q1, q3, len(histories))


class _quiet:
    def __enter__(self):
        import warnings

        self._cm = warnings.catch_warnings()
        self._cm.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        return self._cm.__exit__(*exc)


def plot_bands(bands: Mapping[str, Band], path: str | Path, *, xlabel: str, title: str = "") -> Path:
    """Median line and interquartile band per label; log scale when all values are positive."""
    fig = Figure(figsize=(7.0, 4.2))  # fixed margins: a layout engine would double the drawing time
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.12, top=0.92 if title else 0.97)
    ax = fig.add_subplot()
    positive = True
    for i, (label, band) in enumerate(bands.items()):
        color = color_for(i)
        ax.plot(band.x, band.median, color=color, lw=1.8,
                label=f"{label} (median of {band.n})" if band.n > 1 else label)
        if band.n > 1:
            ax.fill_between(band.x, band.q1, band.q3, color=color, alpha=0.2, lw=0)
        finite = band.q1[np.isfinite(band.q1)]
        positive &= bool(finite.size == 0 or finite.min() > 0)
    if positive and bands:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("best cost so far")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(frameon=False, fontsize="small")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path
