"""Generic figures: convergence curves and box plots. Problem-specific figures come from plugins.

Figures are built on :class:`matplotlib.figure.Figure` objects (no pyplot state, no GUI
backend), so they are safe in worker processes and on machines without a display. They are
rendered in memory and written atomically (:func:`save_figure`), and the text drawn in them is
cut to :data:`MAX_LABEL` / :data:`MAX_TITLE` characters (:func:`label_text`), however long the
names in the input.
"""

from __future__ import annotations

import io
import textwrap
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from metaswarm.base.io import write_bytes_atomic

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
    truncated image behind (:class:`~metaswarm.base.errors.OutputError`), and a symlink planted at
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


def _wrapped_title(fig: Figure, ax, title: str, width: int) -> int:
    """Set a title wrapped to ``width`` characters (never clipped at the figure's edges); returns its lines."""
    if not title:
        return 0
    lines = textwrap.wrap(title, width=width) or [title]
    ax.set_title("\n".join(lines), fontsize="medium")
    return len(lines)


def readable_log_axis(ax, values: np.ndarray) -> None:
    """Log scale whose ticks read as numbers: over less than two decades, labelled 1-2-5 ticks
    in plain notation instead of one lone power of ten."""
    from matplotlib import ticker

    ax.set_yscale("log")
    values = values[np.isfinite(values) & (values > 0)]
    if values.size and values.max() / values.min() < 100:
        ax.yaxis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_minor_locator(ticker.LogLocator(base=10, subs=np.arange(1, 10)))
        ax.yaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:.4g}"))
        ax.yaxis.set_minor_formatter(ticker.NullFormatter())


def convergence_figure(bands: Mapping[str, Band], *, xlabel: str, title: str = "") -> Figure:
    """Median line and interquartile band per label; log scale when all values are positive.

    The legend stands to the right of the axes (never over the curves) and names what the
    shaded band is: the interquartile range (IQR, 25th to 75th percentile) of the runs.
    """
    from matplotlib.patches import Patch

    shaded = any(band.n > 1 for band in bands.values())
    legend_needed = shaded or len(bands) > 1  # a single run is named by the title
    # fixed margins: a layout engine would double the drawing time
    fig = Figure(figsize=(8.6, 4.4) if legend_needed else (7.0, 4.2))
    ax = fig.add_subplot()
    handles, labels, values = [], [], []
    for i, (label, band) in enumerate(bands.items()):
        color = color_for(i)
        label = label_text(label)
        (line,) = ax.plot(band.x, band.median, color=color, lw=1.8)
        if band.n > 1:
            ax.fill_between(band.x, band.q1, band.q3, color=color, alpha=0.2, lw=0)
            handles.append((Patch(color=color, alpha=0.2, lw=0), line))
            labels.append(f"{label}: median of {band.n} runs")
            values.append(band.q1)
        else:
            handles.append(line)
            labels.append(label)
        values.append(band.median)
    finite = np.concatenate(values) if values else np.empty(0)
    finite = finite[np.isfinite(finite)]
    if bands and finite.size and finite.min() > 0:
        readable_log_axis(ax, finite)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("best cost so far")
    ax.grid(True, which="major", alpha=0.3)
    lines = _wrapped_title(fig, ax, label_text(title, MAX_TITLE), width=70 if legend_needed else 60)
    fig.subplots_adjust(left=0.1 if legend_needed else 0.11, right=0.68 if legend_needed else 0.97, bottom=0.12,
                        top=0.95 - 0.055 * lines)
    if legend_needed:
        from matplotlib.legend_handler import HandlerTuple

        legend = ax.legend(handles, [textwrap.fill(t, 30) for t in labels], loc="upper left",
                           bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False, fontsize="small",
                           handler_map={tuple: HandlerTuple(ndivide=1)})
        if shaded:
            legend.set_title("line: median; band: IQR\n(25th-75th percentile)", prop={"size": "small"})
            legend._legend_box.align = "left"
    return fig


def plot_bands(bands: Mapping[str, Band], path: str | Path, *, xlabel: str, title: str = "") -> Path:
    """:func:`convergence_figure` saved to ``path``."""
    fig = convergence_figure(bands, xlabel=xlabel, title=title)
    return save_figure(fig, path, dpi=110)


def plot_convergence(
    runs: Mapping[str, Sequence[Any]],
    path: str | Path,
    *,
    axis: str = "iterations",
    title: str = "",
) -> Path:
    """Best-so-far cost against iterations or FEs: median line and interquartile band per label.

    ``runs`` maps a label to the results of its runs (one run: a plain line): anything with the
    ``history_iterations``, ``history_evaluations`` and ``history_best`` arrays of a
    :class:`~metaswarm.core.result.Result`.
    """
    if axis not in ("iterations", "evaluations"):
        raise ValueError("axis must be 'iterations' or 'evaluations'")
    key = "history_iterations" if axis == "iterations" else "history_evaluations"
    bands = {label: convergence_band([(getattr(r, key), r.history_best) for r in results])
             for label, results in runs.items() if results}
    return plot_bands(bands, path, xlabel="iteration" if axis == "iterations" else "function evaluations", title=title)


def plot_boxes(values: Mapping[str, Sequence[float]], path: str | Path, *, title: str = "", ylabel: str = "final cost") -> Path:
    """:func:`boxes_figure` saved to ``path``."""
    return save_figure(boxes_figure(values, title=title, ylabel=ylabel), path, dpi=120)


def boxes_figure(values: Mapping[str, Sequence[float]], *, title: str = "", ylabel: str = "final cost") -> Figure:
    """Box plot of final costs (one box per label) with the individual runs as dots.

    Labels that would not fit side by side (many boxes, or long names) are drawn slanted, so
    they never overlap."""
    labels = list(values)
    names = [label_text(k) for k in labels]
    slanted = len(labels) > 6 or max((len(n) for n in names), default=0) > 12
    width = 1.4 + (0.55 if slanted else 1.2) * max(1, len(values))
    fig = Figure(figsize=(min(max(width, 4.0), 24.0), 4.0 + (0.07 * max(len(n) for n in names) if slanted else 0.0)),
                 layout="constrained")
    ax = fig.add_subplot()
    data = [np.asarray(values[k], dtype=float) for k in labels]
    data = [v[np.isfinite(v)] for v in data]
    ax.boxplot(data, tick_labels=names, showfliers=False)
    if slanted:
        ax.tick_params(axis="x", labelrotation=40)
        for tick in ax.get_xticklabels():
            tick.set_horizontalalignment("right")
            tick.set_rotation_mode("anchor")
    rng = np.random.default_rng(0)
    for i, v in enumerate(data, start=1):
        ax.scatter(i + rng.uniform(-0.12, 0.12, v.size), v, s=10, color=color_for(i - 1), alpha=0.7, zorder=3)
    ax.set_ylabel(ylabel)
    _wrapped_title(fig, ax, label_text(title, MAX_TITLE), width=max(30, int(12 * fig.get_figwidth())))
    ax.grid(True, axis="y", alpha=0.3)
    return fig
