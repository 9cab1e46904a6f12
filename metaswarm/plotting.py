"""Generic figures: convergence curves and box plots. Problem-specific figures come from plugins.

Figures are built on :class:`matplotlib.figure.Figure` objects (no pyplot state, no GUI
backend), so they are safe in worker processes and on machines without a display.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .result import Result

PALETTE = ("#1b6ca8", "#d1495b", "#2e933c", "#edae49", "#6a4c93", "#00798c", "#8f2d56", "#5c5c5c")


def color_for(index: int) -> str:
    return PALETTE[index % len(PALETTE)]


def _curve_grid(results: Sequence[Result], axis: str) -> tuple[np.ndarray, np.ndarray]:
    """Best-so-far of every run on a common x grid (step-wise, last value carried forward)."""
    key = "history_iterations" if axis == "iterations" else "history_evaluations"
    xs = [np.asarray(getattr(r, key), dtype=float) for r in results]
    grid = np.unique(np.concatenate(xs)) if len(results) > 1 else xs[0]
    if axis == "evaluations" and grid.size > 400:
        grid = np.linspace(grid[0], grid[-1], 400)
    curves = np.empty((len(results), grid.size))
    for i, (x, r) in enumerate(zip(xs, results)):
        idx = np.searchsorted(x, grid, side="right") - 1
        y = np.asarray(r.history_best, dtype=float)
        curves[i] = np.where(idx >= 0, y[np.clip(idx, 0, None)], np.nan)
    return grid, curves


def plot_convergence(
    runs: Mapping[str, Sequence[Result]],
    path: str | Path,
    *,
    axis: str = "iterations",
    title: str = "",
    log: bool | None = None,
) -> Path:
    """Best-so-far cost against iterations or FEs: median line and interquartile band per algorithm.

    ``runs`` maps a label to the results of its runs (one run: a plain line).
    """
    if axis not in ("iterations", "evaluations"):
        raise ValueError("axis must be 'iterations' or 'evaluations'")
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    all_positive = True
    for i, (label, results) in enumerate(runs.items()):
        if not results:
            continue
        grid, curves = _curve_grid(results, axis)
        finite = np.where(np.isfinite(curves), curves, np.nan)
        with np.errstate(all="ignore"):
            med = np.nanmedian(finite, axis=0)
        all_positive &= bool(np.nanmin(finite) > 0) if np.isfinite(finite).any() else True
        color = color_for(i)
        n = len(results)
        ax.plot(grid, med, color=color, lw=1.8, label=f"{label} (median of {n})" if n > 1 else label)
        if n > 1:
            with np.errstate(all="ignore"):
                q1, q3 = np.nanpercentile(finite, [25, 75], axis=0)
            ax.fill_between(grid, q1, q3, color=color, alpha=0.2, lw=0)
    if log if log is not None else all_positive:
        ax.set_yscale("log")
    ax.set_xlabel("iteration" if axis == "iterations" else "function evaluations")
    ax.set_ylabel("best cost so far")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(frameon=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def plot_boxes(values: Mapping[str, Sequence[float]], path: str | Path, *, title: str = "", ylabel: str = "final cost") -> Path:
    """Box plot of final costs (one box per label) with the individual runs as dots."""
    fig = Figure(figsize=(1.4 + 1.2 * max(1, len(values)), 4.0), layout="constrained")
    ax = fig.add_subplot()
    labels = list(values)
    data = [np.asarray(values[k], dtype=float) for k in labels]
    data = [v[np.isfinite(v)] for v in data]
    ax.boxplot(data, tick_labels=labels, showfliers=False)
    rng = np.random.default_rng(0)
    for i, v in enumerate(data, start=1):
        ax.scatter(i + rng.uniform(-0.12, 0.12, v.size), v, s=10, color=color_for(i - 1), alpha=0.7, zorder=3)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, axis="y", alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
