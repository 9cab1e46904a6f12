"""The report's numbers, computed once from the records (:mod:`.model`).

Per group of cells: runs, mean, std, median, best, worst of the final cost (or of
``[reports] measure``), mean FEs, times, the share of runs whose best solution is feasible
(``feasible`` from the problem's ``metaswarm_solution_metrics`` hook; ``feasible_recheck``,
where given, as a second share, and ``feasible_note``) with its Wilson 95 % interval, and
against the group's baseline (``[reports] baseline``, else the leader) the two-sided
rank-sum test of the final costs (exact, :mod:`..stats`) and Fisher's exact test of the
feasible shares, both Holm-corrected over the group, with the Vargha–Delaney effect size beside
them. Rows are ordered by feasible share (where known), then by median final cost, never by a
mean that one infeasible run can decide (:func:`.verdicts.standing`); the first is the group's leader, and
it is named the winner only when it is significantly better than every other row
(:func:`.verdicts.compare_leader`, Holm-corrected). Per section: ranks and average ranks, the Friedman test
with the Nemenyi critical difference, ``[reports] pairs`` per problem and pooled, and the comparisons of
:mod:`.comparisons`.

Records are read one cell at a time, so the memory is that of one cell's histories; the groups
can be computed (and their figures drawn) in local processes (:func:`_map_groups`).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.experiments.spec import Cell, ExperimentSpec, SectionSpec
from metaswarm.experiments.stats import vd_a12, average_ranks, fisher_share, friedman, holm, rank_sum, summarize, wilson_interval
from metaswarm.experiments.store import Store, Task
from metaswarm.experiments.report.comparisons import check_claim, compare_reference
from metaswarm.experiments.report.model import ExperimentReport, FriedmanResult, GroupReport, PairComparison, RowStats, SectionReport
from metaswarm.experiments.report.verdicts import compare_leader, link_shared_cells, standing, standing_ranks


def _cost(v) -> float:
    return float(v)  # Result.to_dict writes non-finite floats as "inf"/"nan" strings


def _metric(record: dict, measure: str, task: Task):
    from metaswarm.base.errors import ConfigError

    value = (record.get("metrics") or {}).get(measure)
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ConfigError(f"[reports] measure = '{measure}': run {task.path} has no numeric metric of that name")
    return value


class _CellData:
    """Final values and curves of one cell, read from its records."""

    def __init__(self, tasks: Sequence[Task], store: Store, shares: Sequence[str] = (), measure: str | None = None):
        self.shares: dict[str, list[bool]] = {k: [] for k in shares}
        self.costs: list[float] = []
        self.fes: list[int] = []
        self.iterations: list[int] = []
        self.times: list[float] = []
        self.cpu: list[float] = []
        self.feasible: list[bool] = []
        self.recheck: list[bool] = []
        self.feasible_note: str | None = None
        self.curves_it: list[tuple[np.ndarray, np.ndarray]] = []
        self.curves_fe: list[tuple[np.ndarray, np.ndarray]] = []
        self.best_cost = math.inf
        self.best_x = None
        self.best_seed = None
        self.best_record = None
        for task in tasks:
            record = store.load(task)
            r = record["result"]
            cost = _cost(r["best_cost"] if measure is None else _metric(record, measure, task))
            self.costs.append(cost)
            self.fes.append(int(r["evaluations"]))
            self.iterations.append(int(r["iterations"]))
            self.times.append(float(r["elapsed_s"]))
            self.cpu.append(float(record["cpu_s"]))
            metrics = record.get("metrics") or {}
            feasible, recheck = metrics.get("feasible"), metrics.get("feasible_recheck")
            if isinstance(feasible, bool):
                self.feasible.append(feasible)
            if isinstance(recheck, bool):
                self.recheck.append(recheck)
            if isinstance(metrics.get("feasible_note"), str):
                self.feasible_note = metrics["feasible_note"]
            for k, values in self.shares.items():
                if isinstance(metrics.get(k), bool):
                    values.append(metrics[k])
            best = np.asarray([_cost(v) for v in r["history_best"]], dtype=float)
            self.curves_it.append((np.asarray(r["history_iterations"]), best))
            self.curves_fe.append((np.asarray(r["history_evaluations"]), best))
            if cost < self.best_cost or self.best_x is None:
                self.best_cost = cost
                self.best_x = np.asarray([_cost(v) for v in r["best_x"]], dtype=float)
                self.best_seed = record["task"]["seed"]
                self.best_record = task.path

    def row(self, cell: Cell, budget_fe: int | None) -> RowStats:
        unspent = None if budget_fe is None else float(np.mean([budget_fe - f for f in self.fes]))
        k, n = int(np.sum(self.feasible)), len(self.feasible)
        return RowStats(
            row=cell.row, problem=cell.problem.label, algorithm=cell.algorithm.label, costs=self.costs,
            stats=summarize(self.costs), mean_fes=float(np.mean(self.fes)),
            mean_iterations=float(np.mean(self.iterations)),
            mean_time_s=float(np.mean(self.times)), total_time_s=float(np.sum(self.times)),
            mean_cpu_s=float(np.mean(self.cpu)), total_cpu_s=float(np.sum(self.cpu)),
            feasible_share=(float(np.mean(self.feasible)) if n else None), feasible_runs=(k if n else None),
            feasible_ci=(wilson_interval(k, n) if n else None),
            best_x=self.best_x, best_seed=self.best_seed, best_record=self.best_record, unspent_fes=unspent,
            recheck_share=(float(np.mean(self.recheck)) if self.recheck else None), feasible_note=self.feasible_note,
            shares={k: (float(np.mean(v)) if v else None) for k, v in self.shares.items()},
        )


def cell_tasks(tasks: Sequence[Task]) -> dict[tuple[str, str, str], list[Task]]:
    """The tasks of every cell, ``(section, problem label, algorithm label)``, in run order."""
    out: dict[tuple[str, str, str], list[Task]] = {}
    for t in tasks:
        out.setdefault((t.section, t.problem_label, t.algorithm_label), []).append(t)
    for group in out.values():
        group.sort(key=lambda t: t.run)
    return out


def section_groups(section: SectionSpec) -> dict[str, list[Cell]]:
    """The section's cells by group, in report order."""
    groups: dict[str, list[Cell]] = {}
    for cell in section.cells():
        groups.setdefault(cell.group, []).append(cell)
    return groups


def group_title(section: SectionSpec, name: str) -> str:
    if not section.is_sweep:
        return name
    target, param = name.split(".", 1)
    return f"{param} ({target} parameter)"


def compute_group(section: SectionSpec, name: str, cells: list[Cell], by_cell, store: Store) -> GroupReport:
    """One group's rows, its best row, the tests against its baseline and its pairs."""
    from metaswarm.base.plotting import convergence_band

    rows: list[RowStats] = []
    bands_it, bands_fe = {}, {}
    for cell in cells:
        data = _CellData(by_cell[(section.name, cell.problem.label, cell.algorithm.label)], store,
                         section.reports.shares, section.reports.measure)
        rows.append(data.row(cell, section.termination.evaluations))
        if section.reports.convergence:
            bands_it[cell.row] = convergence_band(data.curves_it)
            bands_fe[cell.row] = convergence_band(data.curves_fe)
        del data

    alpha = section.reports.alpha
    ranked = [r for r in sorted(rows, key=standing) if r.stats["n"] > 0]
    best = ranked[0].row if ranked else None
    labels = {r.row for r in rows}
    baseline = section.reports.baseline if section.reports.baseline in labels else best
    report = GroupReport(name, group_title(section, name), rows, best, baseline if section.reports.tests else None,
                         bands_iterations=bands_it, bands_evaluations=bands_fe, alpha=alpha)
    if baseline is not None and section.reports.tests and len(rows) > 1:
        test_against(rows, baseline, alpha, named=section.reports.baseline is not None)
    if best is not None and len(rows) > 1:
        report.leader_tests, report.smallest_p = compare_leader(rows, best, alpha)
        report.winner = best if all(t.beats for t in report.leader_tests) else None
    report.pairs = group_pairs(section, rows)
    report.ranks = standing_ranks(rows)
    return report


def test_against(rows: list[RowStats], baseline: str, alpha: float, named: bool = False) -> None:
    """Test every row against the ``baseline`` row: the rank-sum test of the final costs and
    Fisher's exact test of the feasible shares, each Holm-corrected over the rows, with the
    Vargha–Delaney effect size (the probability that a run of the row ends lower than one of the
    baseline). The verdict follows the Holm-corrected rank-sum p and the direction of the effect.
    ``named``: the baseline is the section's ``[reports] baseline``, not the group's best."""
    base = next(r for r in rows if r.row == baseline)
    others = [r for r in rows if r.row != baseline]
    ps = [rank_sum(r.costs, base.costs) for r in others]
    fs = [fisher_share(r.feasible_runs, len(r.costs), base.feasible_runs, len(base.costs))
          if r.feasible_runs is not None and base.feasible_runs is not None else math.nan for r in others]
    for r, p, q, f, fq in zip(others, ps, holm(ps), fs, holm(fs)):
        r.p_value, r.p_holm, r.p_feasible, r.p_feasible_holm = p, q, f, fq
        r.vd_a12 = vd_a12(r.costs, base.costs)
        if math.isnan(q):
            r.verdict = "too few runs to test"
        elif q < alpha:
            r.verdict = "lower cost" if r.vd_a12 > 0.5 else "higher cost"
        else:
            r.verdict = "no significant difference"
    base.verdict = "baseline" if named else "leader (lowest median)"


def _holm_verdicts(pairs: list[PairComparison], alpha: float) -> list[PairComparison]:
    for pair, q in zip(pairs, holm([p.p for p in pairs])):
        pair.p_holm = q
        pair.verdict = ("too few runs to test" if math.isnan(q) else
                        f"{pair.b if pair.margin_median > 0 else pair.a} lower" if q < alpha
                        else "no significant difference")
    return pairs


def group_pairs(section: SectionSpec, rows: list[RowStats]) -> list[PairComparison]:
    """``[reports] pairs`` in one group, Holm-corrected over the pairs of the group."""
    by_row = {r.row: r for r in rows}
    out = []
    for a, b in section.reports.pairs:
        if a in by_row and b in by_row:
            ra, rb = by_row[a], by_row[b]
            out.append(PairComparison(a, b, ra.stats["mean"], rb.stats["mean"], ra.stats["mean"] - rb.stats["mean"],
                                      ra.stats["median"] - rb.stats["median"], rank_sum(ra.costs, rb.costs)))
    return _holm_verdicts(out, section.reports.alpha)


def pooled_pairs(section: SectionSpec, groups: list[GroupReport]) -> list[PairComparison]:
    """``[reports] pairs`` over the runs of every problem together: pooled means and margins, the
    rank-sum p (Holm over the pairs), and in how many problems B stands before A (:func:`.verdicts.standing`:
    feasible share, then median)."""
    out = []
    for a, b in section.reports.pairs:
        runs_a, runs_b, lower = [], [], 0
        for g in groups:
            by_row = {r.row: r for r in g.rows}
            if a in by_row and b in by_row:
                runs_a += by_row[a].costs
                runs_b += by_row[b].costs
                lower += standing(by_row[b]) < standing(by_row[a])
        if not runs_a:
            continue
        sa, sb = summarize(runs_a), summarize(runs_b)
        out.append(PairComparison(a, b, sa["mean"], sb["mean"], sa["mean"] - sb["mean"], sa["median"] - sb["median"],
                                  rank_sum(runs_a, runs_b), b_lower_in=lower, problems=len(groups)))
    return _holm_verdicts(out, section.reports.alpha)


def compute_friedman(section: SectionSpec, groups: list[GroupReport]) -> FriedmanResult | None:
    """The Friedman test of the rows' ranks (:func:`.verdicts.standing`) over the problems, with the cliques of the diagram."""
    from metaswarm.experiments.critical_difference import cliques

    fried = friedman({g.name: dict(g.ranks) for g in groups}, section.reports.alpha)
    if fried is None:
        return None
    return FriedmanResult(fried["labels"], fried["average_ranks"], fried["statistic"], fried["p"], fried["cd"],
                          fried["problems"], fried["alpha"], cliques(fried["average_ranks"], fried["cd"]))


def compute_section(section: SectionSpec, groups: list[GroupReport], runs_per_cell: int) -> SectionReport:
    """What the section shows besides its groups' tables."""
    rows = [r for g in groups for r in g.rows]
    per_cell = {(r.problem, r.algorithm): r.total_cpu_s for r in rows}
    comparison = not section.is_sweep and len(groups) > 1
    return SectionReport(
        section=section, groups=groups, runs_per_cell=runs_per_cell, cpu_s=sum(per_cell.values()),
        show_feasible=any(r.feasible_share is not None for r in rows),
        show_unspent=any((r.unspent_fes or 0) > 0 for r in rows),
        feasible_notes=list(dict.fromkeys(r.feasible_note for r in rows if r.feasible_note)),
        average_ranks=average_ranks({g.name: dict(g.ranks) for g in groups}) if comparison else {},
        pairs_across=pooled_pairs(section, groups) if section.reports.pairs and len(groups) > 1 else [],
        friedman=compute_friedman(section, groups) if comparison else None,
        reference=compare_reference(section, groups) if section.reference is not None else None,
        claim=check_claim(section, groups) if section.claim is not None else None,
        full_runs=section.runs,
    )


# ------------------------------------------------------------------------------------- the groups, in processes
def _group_job(job) -> GroupReport:
    from metaswarm.registry import get_registry

    section, name, cells, by_cell, out = job
    return _group_with_figures(section, name, cells, by_cell, out, get_registry(), lambda m: print(m, file=sys.stderr))


def _group_with_figures(section, name, cells, by_cell, out: Path, registry, warn) -> GroupReport:
    from metaswarm.experiments.report.figures import group_figures

    group = compute_group(section, name, cells, by_cell, Store(out))
    group_figures(section, group, cells, out, registry, warn)
    return group


def _map_groups(jobs: list, workers: int, registry, warn, progress: bool | None = None) -> list[GroupReport]:
    from metaswarm.tools.progress import ProgressReport

    out: list[GroupReport] = []
    with ProgressReport(len(jobs), "tables", "report", mode="off" if progress is False else "auto") as bar:
        if workers <= 1 or len(jobs) <= 1:
            for s, n, c, b, o in jobs:
                out.append(_group_with_figures(s, n, c, b, o, registry, warn))
                bar.update(len(out))
            return out
        from concurrent.futures import ProcessPoolExecutor

        from metaswarm.experiments.runner import init_worker, process_context

        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=process_context(),
                                 initializer=init_worker, initargs=(os.getpid(),)) as pool:  # ends with its parent
            for g in pool.map(_group_job, jobs):
                out.append(g)
                bar.update(len(out))
    return out


def compute_report(experiment: ExperimentSpec, tasks: Sequence[Task], out: Path, *, registry,
                   invocation: dict[str, Any], workers: int = 1,
                   warn: Callable[[str], None] = lambda m: print(m, file=sys.stderr),
                   progress: bool | None = None) -> ExperimentReport:
    """The whole report of the records in ``out``, its group and section figures drawn."""
    from metaswarm.experiments.report.figures import section_figures

    by_cell = cell_tasks(tasks)
    jobs = [(section, name, cells, {k: v for k, v in by_cell.items() if k[0] == section.name}, out)
            for section in experiment.sections for name, cells in section_groups(section).items()]
    done = iter(_map_groups(jobs, workers, registry, warn, progress))
    runs_per_section: dict[str, int] = {}
    for t in tasks:
        runs_per_section[t.section] = max(runs_per_section.get(t.section, 0), t.run + 1)
    sections = []
    for section in experiment.sections:
        groups = [next(done) for _ in section_groups(section)]
        report = compute_section(section, groups, runs_per_section.get(section.name, 0))
        section_figures(report, out)
        sections.append(report)
    link_shared_cells(sections, by_cell)
    return ExperimentReport(experiment.name, experiment.title, experiment.description, invocation, sections)

