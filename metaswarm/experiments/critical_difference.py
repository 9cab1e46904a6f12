"""The critical-difference diagram of a Friedman test (Demšar 2006): average ranks on an axis,
with a bar joining every run of labels whose ranks differ by less than the critical difference."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from matplotlib.figure import Figure


def cliques(ranks: Mapping[str, float], cd: float) -> list[list[str]]:
    """Maximal runs of labels (in rank order) whose average ranks lie within ``cd`` of each other:
    the groups no test at this level tells apart. Runs of one label are left out."""
    order = sorted(ranks, key=ranks.get)
    out: list[list[str]] = []
    for i, label in enumerate(order):
        j = i
        while j + 1 < len(order) and ranks[order[j + 1]] - ranks[label] < cd:
            j += 1
        group = order[i:j + 1]
        if len(group) > 1 and not any(set(group) <= set(g) for g in out):
            out.append(group)
    return out


def plot_critical_difference(ranks: Mapping[str, float], cd: float, path: Path, title: str = "") -> Path:
    """Draw the diagram into ``path`` (PNG): rank 1 (best) at the left."""
    k = len(ranks)
    order = sorted(ranks, key=ranks.get)
    half = (k + 1) // 2
    height = 1.2 + 0.28 * max(half, k - half)
    fig = Figure(figsize=(7.5, height))
    ax = fig.add_subplot()
    ax.set_xlim(0.5, k + 0.5)
    ax.set_ylim(-(max(half, k - half) + 1.5), 1.6)
    ax.axis("off")
    ax.hlines(0, 1, k, color="black", lw=1)
    for r in range(1, k + 1):
        ax.vlines(r, 0, 0.15, color="black", lw=1)
        ax.text(r, 0.25, str(r), ha="center", va="bottom", fontsize=8)
    ax.plot([1, 1 + cd], [1.1, 1.1], color="#d1495b", lw=2)
    ax.text(1 + cd / 2, 1.2, f"CD = {cd:.2f}", ha="center", va="bottom", fontsize=8, color="#d1495b")
    for i, label in enumerate(order):
        r = ranks[label]
        left = i < half
        y = -(i + 1 if left else k - i) * 0.6
        x_text = 0.8 if left else k + 0.2
        ax.plot([r, r, x_text], [0, y, y], color="#1b6ca8", lw=0.8)
        ax.text(x_text, y, f"{label} ({r:.2f})", ha="right" if left else "left", va="center", fontsize=8)
    for n, group in enumerate(cliques(ranks, cd)):
        y = -0.2 - 0.15 * n
        ax.plot([ranks[group[0]] - 0.03, ranks[group[-1]] + 0.03], [y, y], color="black", lw=3)
    if title:
        ax.set_title(title, fontsize=9)
    from metaswarm.base.plotting import save_figure

    return save_figure(fig, path, dpi=110, bbox_inches="tight")
