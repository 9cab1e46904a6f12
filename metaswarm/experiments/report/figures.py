"""The report's figures, drawn from the model: per group the convergence bands (against
iterations and FEs) and box plots of the final costs, the best solutions through the problem's
``metaswarm_solution_report`` hook; per section the critical-difference diagram. Each figure's
path (relative to the report's folder) is recorded in the model for the renderers."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from metaswarm.experiments.spec import Cell, SectionSpec
from metaswarm.experiments.store import slug
from metaswarm.experiments.report.model import GroupReport, SectionReport

#: Files of a solution report shown as figures (the others are listed as data).
IMAGE_SUFFIXES = (".png", ".svg", ".jpg", ".gif")


def group_figures(section: SectionSpec, group: GroupReport, cells: list[Cell], out: Path, registry,
                  warn: Callable[[str], None]) -> None:
    """Draw the group's figures into ``out/figures/SECTION/GROUP`` and list them in ``group.figures``."""
    from metaswarm.base.plotting import plot_bands

    fig_dir = out / "figures" / section.name / slug(group.name)
    rel = lambda p: str(Path(p).relative_to(out))  # noqa: E731
    title = f"{section.title}: {group.title}"
    if section.reports.convergence and group.bands_iterations:
        group.figures.append(rel(plot_bands(group.bands_iterations, fig_dir / "convergence-iterations.png",
                                            xlabel="iteration", title=title)))
        group.figures.append(rel(plot_bands(group.bands_evaluations, fig_dir / "convergence-evaluations.png",
                                            xlabel="function evaluations", title=title)))
    if section.reports.boxes:
        from metaswarm.base.plotting import plot_boxes

        group.figures.append(rel(plot_boxes({r.row: r.costs for r in group.rows}, fig_dir / "final-costs.png",
                                            title=title, ylabel=section.reports.measure_label)))
    if section.reports.solutions:
        _solution_figures(section, group, cells, fig_dir, rel, registry, warn)


def _solution_figures(section, group: GroupReport, cells, fig_dir: Path, rel, registry, warn) -> None:
    problems = {json.dumps(c.problem.spec.model_dump(mode="json"), sort_keys=True) for c in cells}
    if len(problems) != 1:
        return
    try:
        problem = cells[0].problem.spec.build(registry)
        solutions = {r.row: r.best_x for r in group.rows if r.best_x is not None and np.all(np.isfinite(r.best_x))}
        written = registry.solution_report(problem, solutions, fig_dir)
        highlight = section.reports.highlight
        if highlight in solutions:
            written += registry.solution_report(problem, {highlight: solutions[highlight]}, fig_dir / slug(highlight))
        group.figures += [rel(p) for p in written if Path(p).suffix.lower() in IMAGE_SUFFIXES]
        data_files = [f"`{rel(p)}`" for p in written if Path(p).suffix.lower() not in IMAGE_SUFFIXES]
        if data_files:
            group.notes.append("best solutions, as data: " + ", ".join(data_files))
    except Exception as exc:  # a plugin's figure failing must not lose the report
        msg = f"solution figures for {group.name} failed: {type(exc).__name__}: {exc}"
        warn(f"report: {msg}")
        group.notes.append(msg)


def section_figures(report: SectionReport, out: Path) -> None:
    """The critical-difference diagram of the section's Friedman test, if it has one."""
    from metaswarm.experiments.critical_difference import plot_critical_difference

    fried, section = report.friedman, report.section
    if fried is None:
        return
    path = plot_critical_difference(fried.average_ranks, fried.cd, out / "figures" / section.name / "critical-difference.png",
                                    title=f"{section.title}: average ranks over {fried.problems} problems")
    fried.figure = str(path.relative_to(out))
