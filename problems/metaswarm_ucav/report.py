"""Solution metrics and report files for ``metaswarm run --out`` and experiment reports.

The final path of a run is re-checked at ``sample_step = 0.01`` (U12): a dip below the terrain
shorter than the search step can be missed during the search, so ``feasible`` reports the
re-check, and both sets of terms are written.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from metaswarm.io import write_text_atomic
from metaswarm.plotting import save_figure

from .cost import RECHECK_SAMPLE_STEP, TERM_KEYS
from .problem import UcavProblem


def solution_metrics(problem: UcavProblem, x) -> dict:
    """Feasibility re-checked at step 0.01, and every cost term at the search step.

    Keys: ``feasible`` (re-checked), the :data:`~.cost.TERM_KEYS` at the search step (``feasible``
    there as ``feasible_at_search_step``), ``sample_step``, and ``total_recheck``,
    ``L_under_recheck``, ``recheck_sample_step``.
    """
    x = np.asarray(x, dtype=float)
    search = problem.terms(x).row(0)
    fine = problem.terms(x, RECHECK_SAMPLE_STEP).row(0)
    out = {"feasible": fine["feasible"]}
    out.update({k: v for k, v in search.items() if k != "feasible"})
    out.update({"feasible_at_search_step": search["feasible"], "sample_step": problem.sample_step,
                "total_recheck": fine["total"], "L_under_recheck": fine["L_under"],
                "recheck_sample_step": RECHECK_SAMPLE_STEP})
    return out


def path_record(problem: UcavProblem, x, label: str = "") -> dict:
    """Everything about one planned path, as JSON-ready data (the ``path*.json`` files)."""
    x = np.asarray(x, dtype=float)
    path = problem.decode(x)
    sm = path.smooth(problem.scenario, spacing=0.5)
    search = problem.terms(x).row(0)
    fine = problem.terms(x, RECHECK_SAMPLE_STEP).row(0)
    return {
        "problem": problem.name,
        "scenario": problem.scenario.name,
        "label": label,
        "x": x.tolist(),
        "waypoints": path.waypoints.tolist(),
        "terms": {"sample_step": problem.sample_step, **{k: search[k] for k in TERM_KEYS}},
        "terms_recheck": {"sample_step": RECHECK_SAMPLE_STEP, **{k: fine[k] for k in TERM_KEYS}},
        "smoothed": {
            "length": sm.length,
            "points": sm.points.round(6).tolist(),
            "time": sm.time.round(6).tolist(),
            "fillets": [f.to_dict() for f in sm.fillets],
        },
    }


def _slug(label: str) -> str:
    from metaswarm.experiments.store import slug  # the names experiment folders use: short, collisions refused

    return slug(label)


def _cost_text(record: dict) -> str:
    fine = record["terms_recheck"]
    return f"F = {record['terms']['total']:.4f}" + ("" if fine["feasible"] else ", infeasible")


def write_report(problem: UcavProblem, solutions: Mapping[str, np.ndarray], out_dir: Path, *,
                 animation: bool | None = None) -> list[Path]:
    """Write ``path.json`` (one solution) or ``path-<label>.json`` (several), ``plan.png`` and
    ``plan3d.png``; for one solution also ``smoothing.png``, ``terrain.png`` and ``flight.gif``
    (``animation`` forces the GIF on or off). Returns the paths written."""
    from .animation import write_flight_gif
    from .plots import plan_figure, smoothing_figure, terrain_figure, view3d_figure

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    single = len(solutions) == 1
    records = {label: path_record(problem, x, label) for label, x in solutions.items()}
    written: list[Path] = []
    for label, record in records.items():
        target = out_dir / ("path.json" if single else f"path-{_slug(label)}.json")
        write_text_atomic(target, json.dumps(record, indent=1))
        written.append(target)
    if not records:
        return written

    scenario = problem.scenario
    paths = {label: np.asarray(r["waypoints"]) for label, r in records.items()}
    costs = {label: _cost_text(r) for label, r in records.items()}
    figures = [("plan.png", plan_figure(scenario, paths, costs)), ("plan3d.png", view3d_figure(scenario, paths, costs))]
    if single:
        (label, W), = paths.items()
        figures += [("smoothing.png", smoothing_figure(scenario, W, title=f"{label}: path smoothing, Section 5")),
                    ("terrain.png", terrain_figure(scenario))]
    for name, fig in figures:
        save_figure(fig, out_dir / name, dpi=100)
        written.append(out_dir / name)
    if animation if animation is not None else single:
        label, W = next(iter(paths.items()))
        written.append(write_flight_gif(scenario, W, out_dir / "flight.gif", label=label))
    return written
