"""Solution metrics and figures of the SPSO benchmark (``run --out`` and experiment reports).

``feasible`` is the certified verdict: a finite cost by their terms (no threat collision, no node
below ground) **and** no segment below the bilinear terrain between nodes (S2, exact). Their own
verdict, a finite cost, is ``finite``; ``cuts_terrain`` and ``L_under`` report S2.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from metaswarm.base.io import write_labelled_json
from metaswarm.base.plotting import color_for, save_figure

from .benchmark import SpsoProblem

TERRAIN_CMAP = "gist_earth"
THREAT_COLOR = "#c0392b"


def _plain(v):
    v = v.item() if hasattr(v, "item") else v
    if isinstance(v, float) and not np.isfinite(v):
        return str(v)
    return v


FEASIBLE_NOTE = ("SPSO benchmark: a path is feasible when its cost by their terms is finite (no threat collision, "
                 "no node below ground) and no segment between nodes cuts the bilinear terrain (S2, exact by cell "
                 "crossings and roots); the 're-check' column samples every segment every 0.1 map units instead.")

#: Step of the independent re-check of S2 by plain sampling.
RECHECK_STEP = 0.1


def sampled_cut(problem: SpsoProblem, W: np.ndarray, step: float = RECHECK_STEP) -> bool:
    """True if a sample every ``step`` (horizontal) along a segment of the path ``W`` (z above
    ground, one path) lies below the bilinear terrain: plain sampling, independent of S2's roots."""
    grid = problem.cost.bilinear
    A = np.array(W, dtype=float)
    A[:, 2] += grid.height(A[:, 0], A[:, 1])                  # absolute altitudes on the bilinear terrain
    D = np.diff(A, axis=0)
    counts = np.maximum(1, np.ceil(np.hypot(D[:, 0], D[:, 1]) / step)).astype(int)
    seg = np.repeat(np.arange(D.shape[0]), counts + 1)
    s = np.concatenate([np.linspace(0.0, 1.0, c + 1) for c in counts])
    P = A[seg] + s[:, None] * D[seg]
    return bool((P[:, 2] - grid.height(P[:, 0], P[:, 1]) < -1e-9).any())


def solution_metrics(problem: SpsoProblem, x) -> dict:
    """``feasible`` (certified, see the module docstring), ``finite`` (theirs), ``cuts_terrain``,
    ``L_under`` (S2), ``total``, ``J1`` … ``J4``; ``feasible_recheck`` by plain sampling."""
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):          # a run that never found a finite cost has no best path
        return {"feasible": False, "finite": False, "feasible_recheck": False, "feasible_note": FEASIBLE_NOTE}
    t = problem.terms(x)
    out = {k: _plain(v[0]) for k, v in t.items()}
    out["feasible"] = bool(t["finite"][0]) and not bool(t["cuts_terrain"][0])
    out["feasible_recheck"] = bool(t["finite"][0]) and not sampled_cut(problem, problem.decode(x))
    out["feasible_note"] = FEASIBLE_NOTE
    return out


def path_record(problem: SpsoProblem, x, label: str = "") -> dict:
    W = problem.decode(x)
    return {"problem": problem.name, "representation": problem.representation, "label": label,
            "x": np.asarray(x, dtype=float).tolist(), "nodes_above_ground": W.tolist(),
            "nodes_absolute": problem.cost.absolute(W[None])[0].tolist(), "terms": solution_metrics(problem, x)}


def _label(record: dict) -> str:
    t = record["terms"]
    total = t["total"]
    text = f"F = {total:.1f}" if isinstance(total, float) else f"F = {total}"
    return text + (", cuts terrain" if t["cuts_terrain"] else "")


def plan_figure(problem: SpsoProblem, paths: Mapping[str, np.ndarray], labels: Mapping[str, str] | None = None) -> Figure:
    """Plan view: the elevation model, the threats (radius, collision and danger bands), the paths."""
    grid = problem.cost.bilinear
    s = problem.scenario
    fig = Figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(111)
    (x0, x1), (y0, y1) = grid.x_range, grid.y_range
    im = ax.imshow(grid.heights, origin="lower", extent=(x0, x1, y0, y1), cmap=TERRAIN_CMAP, alpha=0.8)
    fig.colorbar(im, ax=ax, shrink=0.8, label="terrain height")
    for tx, ty, r in s.threats:
        ax.add_patch(Circle((tx, ty), r, color=THREAT_COLOR, alpha=0.35, lw=0))
        ax.add_patch(Circle((tx, ty), r + s.drone_size + s.danger_distance, fill=False, ec=THREAT_COLOR, lw=0.8, ls="--"))
    for i, (label, W) in enumerate(paths.items()):
        text = label + (f" ({labels[label]})" if labels and label in labels else "")
        ax.plot(W[:, 0], W[:, 1], "-o", ms=3, lw=1.5, color=color_for(i), label=text)
    ax.plot(*s.start[:2], "ks", ms=7)
    ax.plot(*s.end[:2], "k*", ms=11)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"SPSO benchmark, plan view ({problem.representation} vector)")
    if paths:
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig


def view3d_figure(problem: SpsoProblem, paths: Mapping[str, np.ndarray], labels: Mapping[str, str] | None = None,
                  stride: int = 12) -> Figure:
    """3D view over the real terrain (absolute altitudes; threats as cylinders)."""
    grid = problem.cost.bilinear
    s = problem.scenario
    fig = Figure(figsize=(8.5, 6.5))
    ax = fig.add_subplot(111, projection="3d")
    ny, nx = grid.shape
    cols, rows = np.arange(0, nx, stride), np.arange(0, ny, stride)
    X, Y = np.meshgrid(grid.origin[0] + cols * grid.cell_size[0], grid.origin[1] + rows * grid.cell_size[1])
    Z = grid.heights[np.ix_(rows, cols)]
    ax.plot_surface(X, Y, Z, cmap=TERRAIN_CMAP, alpha=0.6, linewidth=0, antialiased=False)
    top = grid.max_height + s.z_band[1]
    theta = np.linspace(0, 2 * np.pi, 40)
    for tx, ty, r in s.threats:
        hz = np.array([0.0, top])
        T, Hh = np.meshgrid(theta, hz)
        ax.plot_surface(tx + r * np.cos(T), ty + r * np.sin(T), Hh, color=THREAT_COLOR, alpha=0.18, linewidth=0)
    for i, (label, W) in enumerate(paths.items()):
        A = problem.cost.absolute(W[None])[0]
        text = label + (f" ({labels[label]})" if labels and label in labels else "")
        ax.plot(A[:, 0], A[:, 1], A[:, 2], "-o", ms=2.5, lw=1.8, color=color_for(i), label=text)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("altitude")
    ax.set_title("SPSO benchmark, 3D view over the elevation model")
    if paths:
        ax.legend(loc="upper left", fontsize=8)
    return fig


def write_report(problem: SpsoProblem, solutions: Mapping[str, np.ndarray], out_dir: Path) -> list[Path]:
    """``path.json`` (one solution) or ``path-<label>.json``, ``plan.png`` and ``plan3d.png``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    records = {label: path_record(problem, x, label) for label, x in solutions.items()}
    written = write_labelled_json(out_dir, records, "path")
    if not records:
        return written
    paths = {label: np.asarray(r["nodes_above_ground"]) for label, r in records.items()}
    labels = {label: _label(r) for label, r in records.items()}
    for name, fig in (("plan.png", plan_figure(problem, paths, labels)), ("plan3d.png", view3d_figure(problem, paths, labels))):
        written.append(save_figure(fig, out_dir / name, dpi=100))
    return written
