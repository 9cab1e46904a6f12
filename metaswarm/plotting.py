"""Generic figures: convergence curves and box plots. Problem-specific figures come from plugins.

Figures are built on :class:`matplotlib.figure.Figure` objects (no pyplot state, no GUI
backend), so they are safe in worker processes and on machines without a display. They are
rendered in memory and written atomically (:func:`save_figure`), and the text drawn in them is
cut to :data:`MAX_LABEL` / :data:`MAX_TITLE` characters (:func:`label_text`), however long the
names in the input.
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .io import write_bytes_atomic
from .result import Result

PALETTE = ("#1b6ca8", "#d1495b", "#2e933c", "#edae49", "#6a4c93", "#00798c", "#8f2d56", "#5c5c5c")


def color_for(index: int) -> str:
    return PALETTE[index % len(PALETTE)]


MAX_POINTS = 400
#: Longest legend/tick label and title drawn; longer names are cut (drawing 100 kB of text hangs).
MAX_LABEL = 60
MAX_TITLE = 120


def label_text(text: str, limit: int = MAX_LABEL) -> str:
    """``text`` cut to ``limit`` characters for drawing in a figure."""
    text = str(text)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def save_figure(fig, path: str | Path, **savefig_kwargs) -> Path:
    """Render ``fig`` in memory and write it atomically: a full disk or a size limit leaves no
    truncated image behind (:class:`~metaswarm.errors.OutputError`), and a symlink planted at
    ``path`` is replaced, never written through."""
    path = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=path.suffix.lstrip(".").lower() or "png", **savefig_kwargs)
    write_bytes_atomic(path, buffer.getvalue())
    return path


@dataclass
class Band:
    """Median and interquartile band of ``n`` best-so-far curves on a common grid ``x``."""

    x: np.ndarray
    median: np.ndarray
    q1: np.ndarray
    q3: np.ndarray
    n: int


def convergence_band(histories: Sequence[tuple[np.ndarray, np.ndarray]]) -> Band:
    """Median and quartiles of best-so-far curves ``(x, best)`` on their union grid (≤ 400 points).

    Each curve is a step function: its value at ``g`` is the last entry at ``x <= g``. Only
    one group of runs is held at a time, so experiment reports stay flat in memory.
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
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns (no finite cost yet)
        med = np.nanmedian(curves, axis=0)
        q1, q3 = np.nanpercentile(curves, [25, 75], axis=0)
    return Band(grid, med, q1, q3, len(histories))


def plot_bands(bands: Mapping[str, Band], path: str | Path, *, xlabel: str, title: str = "") -> Path:
    """Median line and interquartile band per label; log scale when all values are positive."""
    fig = Figure(figsize=(7.0, 4.2))  # fixed margins: a layout engine would double the drawing time
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.12, top=0.92 if title else 0.97)
    ax = fig.add_subplot()
    positive = True
    for i, (label, band) in enumerate(bands.items()):
        color = color_for(i)
        label = label_text(label)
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
        ax.set_title(label_text(title, MAX_TITLE))
    ax.grid(True, alpha=0.3)
    ax.legend(frameon=False, fontsize="small")
    return save_figure(fig, path, dpi=110)


def plot_convergence(
    runs: Mapping[str, Sequence[Result]],
    path: str | Path,
    *,
    axis: str = "iterations",
    title: str = "",
) -> Path:
    """Best-so-far cost against iterations or FEs: median line and interquartile band per label.

    ``runs`` maps a label to the results of its runs (one run: a plain line).
    """
    if axis not in ("iterations", "evaluations"):
        raise ValueError("axis must be 'iterations' or 'evaluations'")
    key = "history_iterations" if axis == "iterations" else "history_evaluations"
    bands = {label: convergence_band([(getattr(r, key), r.history_best) for r in results])
             for label, results in runs.items() if results}
    return plot_bands(bands, path, xlabel="iteration" if axis == "iterations" else "function evaluations", title=title)


def plot_boxes(values: Mapping[str, Sequence[float]], path: str | Path, *, title: str = "", ylabel: str = "final cost") -> Path:
    """Box plot of final costs (one box per label) with the individual runs as dots."""
    fig = Figure(figsize=(1.4 + 1.2 * max(1, len(values)), 4.0), layout="constrained")
    ax = fig.add_subplot()
    labels = list(values)
    data = [np.asarray(values[k], dtype=float) for k in labels]
    data = [v[np.isfinite(v)] for v in data]
    ax.boxplot(data, tick_labels=[label_text(k) for k in labels], showfliers=False)
    rng = np.random.default_rng(0)
    for i, v in enumerate(data, start=1):
        ax.scatter(i + rng.uniform(-0.12, 0.12, v.size), v, s=10, color=color_for(i - 1), alpha=0.7, zorder=3)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(label_text(title, MAX_TITLE))
    ax.grid(True, axis="y", alpha=0.3)
    return save_figure(fig, path, dpi=120)
