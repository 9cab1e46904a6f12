"""Solution metrics and report files for ``metaswarm run --out`` and experiment reports.

``feasible`` is the certified verdict of the cost model (U12), the one the search used: the
same at any sample step. As an independent cross-check, the final path is also evaluated by
the per-path reference (:mod:`metaswarm_ucav.reference`) with plain sampling at ``sample_step = 0.01``:
``feasible_recheck``, ``total_recheck`` and ``L_under_recheck``. The two verdicts can differ
only for a dip below the terrain too narrow for the re-check's samples to catch.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from metaswarm.base.io import write_labelled_json
from metaswarm.base.plotting import save_figure

from ..cost import RECHECK_SAMPLE_STEP, TERM_KEYS
from ..problem import UcavProblem
from ..reference import path_cost

#: One sentence for reports on how ``feasible`` is decided.
FEASIBLE_NOTE = ("UCAV feasibility is certified (spec U12): from the terrain's curvature bound, every piece of "
                 "the path is proven clear of the terrain or a point below it is found, so the verdict is the "
                 "same at any sample step; the 're-check' column is an independent plain sampling at step 0.01.")
#: The same for a gridded terrain (:mod:`metaswarm_ucav.terrain.grid`): exact, not from a curvature bound.
FEASIBLE_NOTE_GRID = ("UCAV feasibility on a gridded terrain is exact: the length below the bilinear (or nearest) "
                      "terrain comes from the cell crossings and the roots of the clearance in each cell, so the "
                      "verdict is the same at any sample step; the 're-check' column is an independent plain "
                      "sampling at step 0.01.")


def _recheck(problem: UcavProblem, waypoints: np.ndarray) -> dict:
    return path_cost(problem.scenario, waypoints, RECHECK_SAMPLE_STEP)


def solution_metrics(problem: UcavProblem, x) -> dict:
    """The certified terms at the search step and the independent re-check.

    Keys: the :data:`~metaswarm_ucav.cost.TERM_KEYS` (``feasible`` certified), ``sample_step``,
    ``feasible_recheck``, ``total_recheck``, ``L_under_recheck``, ``recheck_sample_step`` and
    ``feasible_note`` (:data:`FEASIBLE_NOTE`, or :data:`FEASIBLE_NOTE_GRID` on a gridded terrain).
    """
    x = np.asarray(x, dtype=float)
    terms = problem.terms(x).row(0)
    fine = _recheck(problem, problem.decode(x).waypoints)
    out = dict(terms)
    out.update({"sample_step": problem.sample_step, "feasible_recheck": bool(fine["feasible"]),
                "total_recheck": fine["total"], "L_under_recheck": fine["L_under"],
                "recheck_sample_step": RECHECK_SAMPLE_STEP,
                "feasible_note": FEASIBLE_NOTE if problem.scenario.terrain.grid is None else FEASIBLE_NOTE_GRID})
    return out


def path_record(problem: UcavProblem, x, label: str = "") -> dict:
    """Everything about one planned path, as JSON-ready data (the ``path*.json`` files)."""
    x = np.asarray(x, dtype=float)
    path = problem.decode(x)
    sm = path.smooth(problem.scenario, spacing=0.5)
    terms = problem.terms(x).row(0)
    fine = _recheck(problem, path.waypoints)
    return {
        "problem": problem.name,
        "scenario": problem.scenario.name,
        "label": label,
        "x": x.tolist(),
        "waypoints": path.waypoints.tolist(),
        "terms": {"sample_step": problem.sample_step, **{k: terms[k] for k in TERM_KEYS}},
        "terms_recheck": {"sample_step": RECHECK_SAMPLE_STEP, "method": "plain sampling (reference)",
                          **{k: fine[k] for k in TERM_KEYS if k in fine}},
        "smoothed": {
            "length": sm.length,
            "points": sm.points.round(6).tolist(),
            "time": sm.time.round(6).tolist(),
            "fillets": [f.to_dict() for f in sm.fillets],
        },
    }


def _cost_text(record: dict) -> str:
    return f"F = {record['terms']['total']:.4f}" + ("" if record["terms"]["feasible"] else ", infeasible")


def explain_order(records: Mapping[str, dict], costs: dict[str, str]) -> dict[str, str]:
    """Add to the label of an infeasible path whose F is below a feasible path's F why that is,
    so that a legend never seems to rank an infeasible path first without a reason."""
    feasible = [r["terms"]["total"] for r in records.values() if r["terms_recheck"]["feasible"]]
    if not feasible:
        return costs
    out = dict(costs)
    for label, r in records.items():
        if r["terms_recheck"]["feasible"] or not r["terms"]["total"] < max(feasible):
            continue
        if r["terms"]["feasible"]:
            out[label] += (f" (F at the search step {r['terms']['sample_step']:g}, which misses a dip below the "
                           f"terrain that the {r['terms_recheck']['sample_step']:g} re-check finds)")
        else:
            out[label] += " (F adds penalties for the infeasible parts, yet stays below a feasible path's F)"
    return out


def write_report(problem: UcavProblem, solutions: Mapping[str, np.ndarray], out_dir: Path, *,
                 animation: bool | None = None) -> list[Path]:
    """Write ``path.json`` (one solution) or ``path-<label>.json`` (several), ``plan.png`` and
    ``plan3d.png``; for one solution also ``smoothing.png``, ``terrain.png`` and ``flight.gif``
    (``animation`` forces the GIF on or off). Returns the paths written."""
    from .animation import write_flight_gif
    from .figures import plan_figure, smoothing_figure, terrain_figure, view3d_figure

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    single = len(solutions) == 1
    records = {label: path_record(problem, x, label) for label, x in solutions.items()}
    written = write_labelled_json(out_dir, records, "path")
    if not records:
        return written

    scenario = problem.scenario
    paths = {label: np.asarray(r["waypoints"]) for label, r in records.items()}
    costs = explain_order(records, {label: _cost_text(r) for label, r in records.items()})
    # the zones at closest approach are drawn for one path: the best feasible one (else the best)
    shown = min(records, key=lambda k: (not records[k]["terms_recheck"]["feasible"], records[k]["terms"]["total"]))
    figures = [("plan.png", plan_figure(scenario, paths, costs, nearest_for=shown)),
               ("plan3d.png", view3d_figure(scenario, paths, costs))]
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
