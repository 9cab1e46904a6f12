"""Runtime ECDFs of bbob runs (the anytime view of COCO: Hansen et al. 2021, "COCO: a platform
for comparing continuous optimizers in a black-box setting", Optim. Methods Softw. 36(1)).

A *runtime* is the number of FEs a run needed to reach ``f_opt + Δ`` for a target precision
``Δ``; the ECDF over all (run, target) pairs, against ``FEs / d``, is the share of problems
solved by then. The targets are COCO's default, 51 precisions log-uniform in ``[1e-8, 1e2]``.
Runtimes come from the runs' best-so-far histories, which metaswarm records once per
iteration: a runtime is the FE count at the end of the iteration that reached the target (at
most one population later than the exact evaluation, which COCO's own data holds).
Unsuccessful runs contribute no runtime (COCO's simulated restarts are left to ``cocopp``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from metaswarm.base.plotting import color_for

#: Line styles after the palette's first colours, so that six or more algorithms stay apart.
STYLES = ("-", "-", "-", "-", "--", "--", "-.", "-.", ":")

#: COCO's default targets: 51 precisions from 1e2 down to 1e-8.
TARGETS = 10.0 ** np.linspace(2, -8, 51)


def runtimes(evaluations: np.ndarray, best: np.ndarray, f_opt: float, targets: np.ndarray = TARGETS) -> np.ndarray:
    """FEs to reach each target precision (``inf`` where never reached), from a best-so-far history."""
    precision = np.asarray(best, dtype=float) - f_opt
    reached = precision[None, :] <= targets[:, None]  # (T, H); non-increasing history: a suffix is True
    first = reached.argmax(axis=1)
    return np.where(reached.any(axis=1), np.asarray(evaluations, dtype=float)[first], np.inf)


def coco_runtimes(dat: str, targets: np.ndarray = TARGETS) -> np.ndarray:
    """FEs to reach each target precision (``inf`` where never reached), from COCO's ``.dat`` log
    of one run: its first column counts f-evaluations, its third is COCO's best precision
    (``f − f_opt`` on bbob; ``f − f_opt + Σ max(0, g_j)`` on bbob-constrained). The log holds a
    row for each target COCO's logger passes, so a runtime here is exact."""
    rows = [line.split() for line in dat.splitlines() if line.strip() and not line.startswith("%")]
    if not rows:
        return np.full(targets.shape, np.inf)
    evaluations = np.array([float(r[0]) for r in rows])
    precision = np.minimum.accumulate(np.array([float(r[2]) for r in rows]))
    return runtimes(evaluations, precision, 0.0, targets)


@dataclass
class RunRuntimes:
    """The runtimes of one run to every target, and what it was."""

    algorithm: str
    function: int
    dim: int
    instance: int
    group: str
    budget: int
    runtimes: np.ndarray  # (T,)


def ecdf(runs: Sequence[RunRuntimes], grid: np.ndarray) -> np.ndarray:
    """Share of (run, target) pairs with ``runtime / d <= grid`` (``grid`` in FEs / d)."""
    if not runs:
        return np.full(grid.shape, np.nan)
    scaled = np.concatenate([r.runtimes / r.dim for r in runs])
    scaled = np.sort(scaled[np.isfinite(scaled)])
    total = sum(r.runtimes.size for r in runs)
    return np.searchsorted(scaled, grid, side="right") / total


def solved_share(runs: Sequence[RunRuntimes]) -> float:
    """Share of (run, target) pairs reached within the budget (the ECDF's last value)."""
    if not runs:
        return float("nan")
    total = sum(r.runtimes.size for r in runs)
    return float(sum(np.isfinite(r.runtimes).sum() for r in runs) / total)


def plot_ecdfs(panels: Mapping[str, Mapping[str, Sequence[RunRuntimes]]], path: Path, *, title: str,
               max_budget: float) -> Path:
    """One panel per entry of ``panels`` (title → algorithm → runs), an ECDF line per algorithm."""
    grid = np.logspace(0, np.log10(max(max_budget, 10.0)), 300)
    n = len(panels)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(4.2 * cols, 3.2 * rows), layout="constrained")
    algorithms = list(dict.fromkeys(a for runs in panels.values() for a in runs))
    for k, (panel, by_alg) in enumerate(panels.items()):
        ax = fig.add_subplot(rows, cols, k + 1)
        for j, alg in enumerate(algorithms):
            runs = by_alg.get(alg, ())
            if not runs:
                continue
            ax.step(grid, ecdf(runs, grid), where="post", color=color_for(j if j < 4 else j + 2), label=alg, lw=1.6,
                    linestyle=STYLES[j % len(STYLES)])
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(panel, fontsize=10)
        ax.set_xlabel("FEs / d")
        ax.set_ylabel("share of (run, target) pairs")
        ax.grid(True, alpha=0.3)
    fig.axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle(title)
    from metaswarm.base.plotting import save_figure

    return save_figure(fig, path, dpi=110)
