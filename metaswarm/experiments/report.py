"""The report of an experiment: ``REPORT.md``, ``summary.csv``, ``summary.json``, figures (PNG).

Per group of cells (a problem of a comparison; a swept parameter of a sweep), for every
algorithm (or value): runs, mean, std, median, best, worst of the final cost, mean FEs, mean
time, the share of runs whose best solution is feasible (``feasible`` from the problem's
``metaswarm_solution_metrics`` hook; ``feasible_recheck``, where given, as a second "re-check"
column, and ``feasible_note``, a sentence on how feasibility is decided, under the section)
with its Wilson 95 % interval, and against the group's baseline (``[reports] baseline``, else
the best one by mean) the two-sided rank-sum test of the final costs (exact, :mod:`.stats`)
and Fisher's exact test of the feasible shares, both Holm-corrected over the group, with the
Vargha–Delaney A12 beside them; average ranks across problems with the Friedman test and a
critical-difference diagram; convergence curves
(median and interquartile band over runs, against iterations and against FEs); box plots; the
best solution of every algorithm through the problem's ``metaswarm_solution_report`` hook; and,
where the section has ``[reference]`` values, our table beside the published one with the
orderings compared in plain words.

Records are read one cell at a time, so the report's memory is that of one cell's histories.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.io import write_text_atomic
from metaswarm.experiments.spec import Cell, ExperimentSpec, SectionSpec
from metaswarm.experiments.stats import EXACT_UP_TO, a12, average_ranks, effect_words, fisher_share, friedman, holm, rank_sum, ranks, summarize, wilson_interval
from metaswarm.experiments.store import Store, Task, slug

#: Files of a solution report shown as figures (the others are listed as data).
IMAGE_SUFFIXES = (".png", ".svg", ".jpg", ".gif")

#: Fields of summary.json/summary.csv that depend on the machine, not on the seeds.
TIMING_FIELDS = ("mean_time_s", "total_time_s", "mean_cpu_s", "total_cpu_s")


@dataclass
class RowStats:
    """One row of a table: one cell's runs, reduced."""

    row: str
    problem: str
    algorithm: str
    costs: list[float]
    stats: dict[str, float]
    mean_fes: float
    mean_iterations: float
    mean_time_s: float
    total_time_s: float
    mean_cpu_s: float
    total_cpu_s: float
    feasible_share: float | None
    feasible_runs: int | None
    feasible_ci: tuple[float, float] | None
    best_x: np.ndarray | None
    best_seed: int | None
    best_record: str | None
    unspent_fes: float | None = None
    recheck_share: float | None = None
    feasible_note: str | None = None
    shares: dict[str, float | None] = field(default_factory=dict)
    p_value: float = math.nan
    p_holm: float = math.nan
    a12: float = math.nan
    p_feasible: float = math.nan
    p_feasible_holm: float = math.nan
    verdict: str = ""


@dataclass
class GroupReport:
    name: str
    title: str
    rows: list[RowStats]
    best: str | None
    baseline: str | None = None
    figures: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    pairs: list[dict[str, Any]] = field(default_factory=list)


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        if math.isnan(v):
            return "–"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return f"{v:.{digits}g}"
    return str(v)


def _upper_first(text: str) -> str:
    return text[:1].upper() + text[1:]


def _p_is(p: float) -> str:
    """``p = 0.053`` or ``p < 1e-4``, for sentences."""
    text = _fmt_p(p)
    return f"p {text[0]} {text[1:]}" if text.startswith("<") else f"p = {text}"


def _fmt_p(p: float) -> str:
    if p is None or math.isnan(p):
        return "–"
    return "<1e-4" if p < 1e-4 else f"{p:.4f}" if p < 0.01 else f"{p:.3f}"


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


def _cell_tasks(tasks: Sequence[Task]) -> dict[tuple[str, str, str], list[Task]]:
    out: dict[tuple[str, str, str], list[Task]] = {}
    for t in tasks:
        out.setdefault((t.section, t.problem_label, t.algorithm_label), []).append(t)
    for group in out.values():
        group.sort(key=lambda t: t.run)
    return out


def _groups(section: SectionSpec) -> dict[str, list[Cell]]:
    groups: dict[str, list[Cell]] = {}
    for cell in section.cells():
        groups.setdefault(cell.group, []).append(cell)
    return groups


def _group_report(section: SectionSpec, name: str, cells: list[Cell], by_cell, store: Store, out: Path,
                  registry, warn: Callable[[str], None]) -> GroupReport:
    from metaswarm.base.plotting import convergence_band, plot_bands

    rows: list[RowStats] = []
    bands_it, bands_fe = {}, {}
    budget_fe = section.termination.evaluations
    for cell in cells:
        tasks = by_cell[(section.name, cell.problem.label, cell.algorithm.label)]
        data = _CellData(tasks, store, section.reports.shares, section.reports.measure)
        stats = summarize(data.costs)
        unspent = None
        if budget_fe is not None:
            unspent = float(np.mean([budget_fe - f for f in data.fes]))
        rows.append(RowStats(
            row=cell.row, problem=cell.problem.label, algorithm=cell.algorithm.label, costs=data.costs, stats=stats,
            mean_fes=float(np.mean(data.fes)), mean_iterations=float(np.mean(data.iterations)),
            mean_time_s=float(np.mean(data.times)), total_time_s=float(np.sum(data.times)),
            mean_cpu_s=float(np.mean(data.cpu)), total_cpu_s=float(np.sum(data.cpu)),
            feasible_share=(float(np.mean(data.feasible)) if data.feasible else None),
            feasible_runs=(int(np.sum(data.feasible)) if data.feasible else None),
            feasible_ci=(wilson_interval(int(np.sum(data.feasible)), len(data.feasible)) if data.feasible else None),
            best_x=data.best_x, best_seed=data.best_seed, best_record=data.best_record, unspent_fes=unspent,
            recheck_share=(float(np.mean(data.recheck)) if data.recheck else None), feasible_note=data.feasible_note,
            shares={k: (float(np.mean(v)) if v else None) for k, v in data.shares.items()},
        ))
        if section.reports.convergence:
            bands_it[cell.row] = convergence_band(data.curves_it)
            bands_fe[cell.row] = convergence_band(data.curves_fe)
        del data

    means = {r.row: r.stats["mean"] for r in rows}
    finite = {k: v for k, v in means.items() if math.isfinite(v)}
    best = min(finite, key=finite.get) if finite else None
    group_title = name if not section.is_sweep else f"{name.split('.', 1)[1]} ({name.split('.', 1)[0]} parameter)"
    baseline = section.reports.baseline if section.reports.baseline in means else best
    report = GroupReport(name, group_title, rows, best, baseline if section.reports.tests else None)
    if baseline is not None and section.reports.tests and len(rows) > 1:
        test_against(rows, baseline, section.reports.alpha, named=section.reports.baseline is not None)

    report.pairs = _pairs(section, rows)
    fig_dir = out / "figures" / section.name / slug(name)
    rel = lambda p: str(Path(p).relative_to(out))  # noqa: E731
    title = f"{section.title}: {group_title}"
    if section.reports.convergence and bands_it:
        report.figures.append(rel(plot_bands(bands_it, fig_dir / "convergence-iterations.png", xlabel="iteration", title=title)))
        report.figures.append(rel(plot_bands(bands_fe, fig_dir / "convergence-evaluations.png",
                                             xlabel="function evaluations", title=title)))
    if section.reports.boxes:
        from metaswarm.base.plotting import plot_boxes

        report.figures.append(rel(plot_boxes({r.row: r.costs for r in rows}, fig_dir / "final-costs.png", title=title,
                                             ylabel=section.reports.measure_label)))
    if section.reports.solutions:
        problems = {json.dumps(c.problem.spec.model_dump(mode="json"), sort_keys=True) for c in cells}
        if len(problems) == 1:
            try:
                problem = cells[0].problem.spec.build(registry)
                solutions = {r.row: r.best_x for r in rows if r.best_x is not None and np.all(np.isfinite(r.best_x))}
                written = registry.solution_report(problem, solutions, fig_dir)
                highlight = section.reports.highlight
                if highlight in solutions:
                    written += registry.solution_report(problem, {highlight: solutions[highlight]},
                                                        fig_dir / slug(highlight))
                report.figures += [rel(p) for p in written if Path(p).suffix.lower() in IMAGE_SUFFIXES]
                data_files = [f"`{rel(p)}`" for p in written if Path(p).suffix.lower() not in IMAGE_SUFFIXES]
                if data_files:
                    report.notes.append("best solutions, as data: " + ", ".join(data_files))
            except Exception as exc:  # a plugin's figure failing must not lose the report
                msg = f"solution figures for {name} failed: {type(exc).__name__}: {exc}"
                warn(f"report: {msg}")
                report.notes.append(msg)
    return report


def test_against(rows: list[RowStats], baseline: str, alpha: float, named: bool = False) -> None:
    """Test every row against the ``baseline`` row: the rank-sum test of the final costs and
    Fisher's exact test of the feasible shares, each Holm-corrected over the rows, with A12
    (the probability that a run of the row ends lower than one of the baseline). The verdict
    follows the Holm-corrected rank-sum p and the direction of A12. ``named``: the baseline is
    the section's ``[reports] baseline``, not the group's best."""
    base = next(r for r in rows if r.row == baseline)
    others = [r for r in rows if r.row != baseline]
    ps = [rank_sum(r.costs, base.costs) for r in others]
    fs = [fisher_share(r.feasible_runs, len(r.costs), base.feasible_runs, len(base.costs))
          if r.feasible_runs is not None and base.feasible_runs is not None else math.nan for r in others]
    for r, p, q, f, fq in zip(others, ps, holm(ps), fs, holm(fs)):
        r.p_value, r.p_holm, r.p_feasible, r.p_feasible_holm = p, q, f, fq
        r.a12 = a12(r.costs, base.costs)
        if math.isnan(q):
            r.verdict = "too few runs to test"
        elif q < alpha:
            r.verdict = "lower cost" if r.a12 > 0.5 else "higher cost"
        else:
            r.verdict = "no significant difference"
    base.verdict = "baseline" if named else "best (lowest mean)"


def _pairs(section: SectionSpec, rows: list[RowStats]) -> list[dict[str, Any]]:
    """``[reports] pairs``: each pair's means, margin (difference of means and of medians), the
    two-sided rank-sum p and its Holm correction over the pairs of the group."""
    by_row = {r.row: r for r in rows}
    out = []
    for a, b in section.reports.pairs:
        if a not in by_row or b not in by_row:
            continue
        ra, rb = by_row[a], by_row[b]
        out.append({"a": a, "b": b, "mean_a": ra.stats["mean"], "mean_b": rb.stats["mean"],
                    "margin_mean": ra.stats["mean"] - rb.stats["mean"],
                    "margin_median": ra.stats["median"] - rb.stats["median"],
                    "p": rank_sum(ra.costs, rb.costs)})
    for pair, q in zip(out, holm([p["p"] for p in out])):
        pair["p_holm"] = q
        if math.isnan(q):
            pair["verdict"] = "too few runs to test"
        elif q < section.reports.alpha:
            pair["verdict"] = f"{pair['b'] if pair['margin_median'] > 0 else pair['a']} lower"
        else:
            pair["verdict"] = "no significant difference"
    return out


def _pairs_across(section: SectionSpec, groups: list[GroupReport]) -> list[dict[str, Any]]:
    """``[reports] pairs`` over the runs of every problem together: pooled means and margins, the
    rank-sum p (Holm over the pairs), and in how many problems B's mean is lower."""
    out = []
    for a, b in section.reports.pairs:
        runs_a, runs_b, lower = [], [], 0
        for g in groups:
            by_row = {r.row: r for r in g.rows}
            if a in by_row and b in by_row:
                runs_a += by_row[a].costs
                runs_b += by_row[b].costs
                lower += by_row[b].stats["mean"] < by_row[a].stats["mean"]
        if not runs_a:
            continue
        sa, sb = summarize(runs_a), summarize(runs_b)
        out.append({"a": a, "b": b, "mean_a": sa["mean"], "mean_b": sb["mean"], "margin_mean": sa["mean"] - sb["mean"],
                    "margin_median": sa["median"] - sb["median"], "p": rank_sum(runs_a, runs_b),
                    "b_lower_in": lower, "problems": len(groups)})
    for pair, q in zip(out, holm([p["p"] for p in out])):
        pair["p_holm"] = q
        pair["verdict"] = ("too few runs to test" if math.isnan(q) else
                           f"{pair['b'] if pair['margin_median'] > 0 else pair['a']} lower" if q < section.reports.alpha
                           else "no significant difference")
    return out


def _pairs_markdown(section: SectionSpec, g: GroupReport) -> list[str]:
    what = section.reports.measure_label
    rows = [[p["a"], p["b"], _fmt(p["mean_a"]), _fmt(p["mean_b"]), _fmt(p["margin_mean"]), _fmt(p["margin_median"]),
             _fmt_p(p["p"]), _fmt_p(p["p_holm"]), p["verdict"]] for p in g.pairs]
    return [f"Pairs ({what}; margin = A − B; two-sided rank-sum, Holm-corrected over the pairs):", "",
            _table(["A", "B", "mean A", "mean B", "margin (means)", "margin (medians)", "p", "p (Holm)", "verdict"], rows), ""]


def _row_json(section: SectionSpec, group: GroupReport, r: RowStats, rank: float | None) -> dict[str, Any]:
    def num(v):
        return None if v is None or (isinstance(v, float) and math.isnan(v)) else v

    return {
        "section": section.name, "group": group.name, "row": r.row, "problem": r.problem, "algorithm": r.algorithm,
        **{k: num(v) for k, v in r.stats.items()},
        "mean_fes": r.mean_fes, "mean_iterations": r.mean_iterations, "unspent_fes": num(r.unspent_fes),
        "mean_time_s": r.mean_time_s, "total_time_s": r.total_time_s,
        "mean_cpu_s": r.mean_cpu_s, "total_cpu_s": r.total_cpu_s,
        "feasible_share": r.feasible_share, "feasible_recheck_share": r.recheck_share,
        "feasible_ci_low": None if r.feasible_ci is None else num(r.feasible_ci[0]),
        "feasible_ci_high": None if r.feasible_ci is None else num(r.feasible_ci[1]),
        "baseline": group.baseline, "p_value": num(r.p_value), "p_holm": num(r.p_holm), "a12": num(r.a12),
        "p_feasible": num(r.p_feasible), "p_feasible_holm": num(r.p_feasible_holm),
        **{f"{k}_share": v for k, v in r.shares.items()},
        "verdict": r.verdict, "rank": rank, "best_run_seed": r.best_seed, "best_run_record": r.best_record,
        "final_costs": [c if math.isfinite(c) else str(c) for c in r.costs],
    }


# ------------------------------------------------------------------------------------- reference
def compare_orderings(reference: dict[str, float], ours: dict[str, float], costs: dict[str, list[float]],
                      alpha: float, ref_name: str = "the paper",
                      tested: dict[frozenset, float] | None = None) -> tuple[list[str], dict[str, Any]]:
    """Plain-words comparison of two orderings (lower is better) over their common labels.

    Every p-value in the words is Holm-corrected and is the one a table shows: ``tested`` maps a
    pair of labels to the p of the group's table (pairs with its baseline); the other pairs the
    words need are tested here as one family, Holm-corrected over it, and returned in
    ``facts["extra_tests"]`` for a table of their own.
    """
    tested = dict(tested or {})
    labels = [k for k in reference if k in ours and math.isfinite(ours[k])]
    ref_order = sorted(labels, key=lambda k: reference[k])
    our_order = sorted(labels, key=lambda k: ours[k])
    lines = [f"{_upper_first(ref_name)}: {' < '.join(ref_order)}; ours: {' < '.join(our_order)}."]
    pairs = [(a, b) for i, a in enumerate(labels) for b in labels[i + 1:]]
    agree, disagree = [], []
    for a, b in pairs:
        ref_lt = reference[a] < reference[b]
        our_lt = ours[a] < ours[b]
        (agree if ref_lt == our_lt else disagree).append((a, b) if ref_lt else (b, a))
    same_best = bool(labels) and ref_order[0] == our_order[0]
    needed = [] if ref_order == our_order else disagree + ([] if same_best else [(ref_order[0], our_order[0])])
    extra = [pair for pair in dict.fromkeys(tuple(sorted(p)) for p in needed) if frozenset(pair) not in tested]
    raw = [rank_sum(costs[a], costs[b]) for a, b in extra]
    extra_tests = []
    for (a, b), p, q in zip(extra, raw, holm(raw)):
        tested[frozenset((a, b))] = q
        extra_tests.append({"pair": [a, b], "p": p, "p_holm": q, "a12": a12(costs[a], costs[b])})

    def sig(a: str, b: str) -> str:
        q = tested.get(frozenset((a, b)), math.nan)
        word = "significant" if q < alpha else "not significant" if not math.isnan(q) else "untested"
        return f"Holm-corrected rank-sum {_p_is(q)}, {word}"

    if ref_order == our_order:
        lines.append("The ordering agrees fully.")
    else:
        if same_best:
            lines.append(f"Both find {ref_order[0]} best.")
        else:
            lines.append(f"{_upper_first(ref_name)} finds {ref_order[0]} best; we find {our_order[0]} best "
                         f"({sig(our_order[0], ref_order[0])} at {alpha:g}).")
        if ref_order[-1] == our_order[-1]:
            lines.append(f"Both find {ref_order[-1]} worst.")
        else:
            lines.append(f"{_upper_first(ref_name)} finds {ref_order[-1]} worst; we find {our_order[-1]} worst.")
        lines.append(f"{len(agree)} of {len(pairs)} pairs are ordered as in {ref_name}.")
        for lo, hi in disagree:
            lines.append(f"- {lo} vs {hi}: {ref_name} has {lo} lower ({_fmt(reference[lo])} vs {_fmt(reference[hi])}); "
                         f"we find {hi} lower ({_fmt(ours[hi])} vs {_fmt(ours[lo])}; {sig(lo, hi)}).")
    return lines, {"reference_order": ref_order, "our_order": our_order, "same_best": same_best,
                   "same_worst": bool(labels) and ref_order[-1] == our_order[-1],
                   "pairs_agreeing": len(agree), "pairs": len(pairs), "identical": ref_order == our_order,
                   "extra_tests": extra_tests}


# ------------------------------------------------------------------------------------- markdown
def _budget(section: SectionSpec) -> str:
    def text(t: dict) -> str:
        return ", ".join(f"{k} = {v:,}" if isinstance(v, int) else f"{k} = {v}" for k, v in t.items() if v is not None)

    if section.run.get("kind", "optimize") != "optimize":
        params = {k: v for k, v in section.run.items() if k != "kind"}
        return f"run kind {section.run['kind']}" + (f" ({text(params)})" if params else "") + \
            " with the problems' and algorithms' own run parameters"
    out = text(section.termination.model_dump()) or "each algorithm's planned length"
    overrides = [f"{a.label}: {text(a.termination)}" for a in section.algorithms if a.termination]
    return out + (f" (except {'; '.join(overrides)})" if overrides else "")


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    line = "| " + " | ".join(headers) + " |"
    sep = "|" + "|".join("---" if i == 0 else "---:" for i in range(len(headers))) + "|"
    body = ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join([line, sep, *body])


def _group_markdown(section: SectionSpec, g: GroupReport, show_feasible: bool, show_unspent: bool) -> list[str]:
    md = [f"#### {g.title}", ""]
    head = ["algorithm" if not section.is_sweep else "value", "runs", "mean", "std", "median", "best", "worst",
            "mean FEs"]
    if show_unspent:
        head.append("unspent FEs")
    head += ["mean time (s)", "mean CPU (s)"]
    tests = section.reports.tests and len(g.rows) > 1 and g.baseline is not None
    against = "baseline" if section.reports.baseline is not None else "best"
    show_recheck = show_feasible and any(r.recheck_share is not None for r in g.rows)
    if show_feasible:
        head.append("feasible (95% CI)")
        if show_recheck:
            head.append("re-check")
        if tests:
            head.append(f"p feasible (Fisher vs {against}, Holm)")
    head += list(section.reports.shares)
    if tests:
        head += [f"p (rank-sum vs {against})", "p (Holm)", f"A12 vs {against}", "verdict"]
    rows = []
    for r in g.rows:
        name = f"**{r.row}**" if r.row == g.best else r.row
        if r.row == g.baseline and section.reports.baseline is not None:
            name += " (baseline)"
        if section.is_sweep:
            name += "" if r.row != _base_row(section, g) else " (base)"
        cells = [name, str(r.stats["n"]) + (f" (+{r.stats['n_invalid']} invalid)" if r.stats["n_invalid"] else ""),
                 _fmt(r.stats["mean"]), _fmt(r.stats["std"], 3), _fmt(r.stats["median"]), _fmt(r.stats["best"]),
                 _fmt(r.stats["worst"]), f"{r.mean_fes:,.0f}"]
        if show_unspent:
            cells.append(f"{r.unspent_fes:,.0f}" if r.unspent_fes is not None else "–")
        cells += [f"{r.mean_time_s:.3f}", f"{r.mean_cpu_s:.3f}"]
        is_base = r.row == g.baseline
        if show_feasible:
            cells.append(_share(r))
            if show_recheck:
                cells.append("–" if r.recheck_share is None else f"{100 * r.recheck_share:.0f}%")
            if tests:
                cells.append("" if is_base else _fmt_p(r.p_feasible_holm))
        cells += ["–" if r.shares.get(k) is None else f"{100 * r.shares[k]:.0f}%" for k in section.reports.shares]
        if tests:
            cells += ["" if is_base else _fmt_p(r.p_value), "" if is_base else _fmt_p(r.p_holm),
                      "" if is_base else f"{r.a12:.2f} ({effect_words(r.a12)})" if not math.isnan(r.a12) else "–",
                      r.verdict]
        rows.append(cells)
    md += [_table(head, rows), ""]
    if g.pairs:
        md += _pairs_markdown(section, g)
    for fig in g.figures:
        md.append(f"![{Path(fig).stem}]({fig})")
    if g.figures:
        md.append("")
    md += [f"- {n}" for n in g.notes]
    if g.notes:
        md.append("")
    return md


def _share(r: RowStats) -> str:
    """``90% (74–97%)``: the feasible share with its Wilson 95 % interval."""
    if r.feasible_share is None:
        return "–"
    lo, hi = r.feasible_ci
    return f"{100 * r.feasible_share:.0f}% ({100 * lo:.0f}–{100 * hi:.0f}%)"


def _base_row(section: SectionSpec, g: GroupReport) -> str:
    target, param = g.name.split(".", 1)
    spec = section.problems[0].spec if target == "problem" else section.algorithms[0].spec
    from metaswarm.experiments.spec import _fmt as fmt_value, _param_of

    return f"{param}={fmt_value(_param_of(spec, param))}"


def write_report(
    experiment: ExperimentSpec,
    tasks: Sequence[Task],
    store: Store,
    out: Path,
    *,
    registry,
    invocation: dict[str, Any],
    workers: int = 1,
    warn: Callable[[str], None] = lambda m: print(m, file=sys.stderr),
    progress: bool | None = None,
) -> Path:
    """Write REPORT.md, summary.csv, summary.json and the figures; returns the REPORT.md path.

    With ``workers > 1`` the groups (their records and figures) are done in that many local
    processes; the text is the same either way. ``progress`` (default: on a terminal a bar,
    else a line every few seconds on stderr; ``False``: silent) shows the tables as they are done.
    """
    out = Path(out)
    by_cell = _cell_tasks(tasks)
    jobs = [(section, name, cells, {k: v for k, v in by_cell.items() if k[0] == section.name}, out)
            for section in experiment.sections for name, cells in _groups(section).items()]
    done = iter(_map_groups(jobs, workers, registry, warn, progress))
    runs_per_section: dict[str, int] = {}
    for t in tasks:
        runs_per_section[t.section] = max(runs_per_section.get(t.section, 0), t.run + 1)
    md: list[str] = [f"# {experiment.title}", ""]
    if experiment.description:
        md += [experiment.description.strip(), ""]
    md += _invocation_markdown(invocation)
    head_at = len(md)
    summary_lines: list[str] = []
    sections_json = []
    csv_rows: list[dict[str, Any]] = []
    for section in experiment.sections:
        groups = [next(done) for _ in _groups(section)]
        if len(experiment.sections) > 1 or section.title != experiment.title:
            md += [f"## {section.title}", ""]
        if section.description and section.description != experiment.description:
            md += [section.description.strip(), ""]
        n_runs = runs_per_section.get(section.name, 0)
        per_cell = {(r.problem, r.algorithm): r.total_cpu_s for g in groups for r in g.rows}
        cpu = sum(per_cell.values())  # a sweep's base cell is a row of every group: counted once
        md += [f"{n_runs} runs per cell; budget: {_budget(section)}; base seed {section.seed}; "
               f"CPU time of the runs {cpu:.3g} s. "
               + ("Final cost = best cost found in a run. " if section.reports.measure is None else
                  f"Compared: the metric {section.reports.measure} of each run. ") + _tests_sentence(section), ""]
        show_feasible = any(r.feasible_share is not None for g in groups for r in g.rows)
        md += [f"{n}" for n in dict.fromkeys(r.feasible_note for g in groups for r in g.rows if r.feasible_note)]
        md += [""] if md[-1] != "" else []
        show_unspent = any((r.unspent_fes or 0) > 0 for g in groups for r in g.rows)
        group_ranks: dict[str, dict[str, float]] = {}
        for g in groups:
            group_ranks[g.name] = ranks({r.row: r.stats["mean"] for r in g.rows})
            md += _group_markdown(section, g, show_feasible, show_unspent)
        avg = {}
        if not section.is_sweep and len(groups) > 1:
            avg = average_ranks({g.name: {r.row: r.stats["mean"] for r in g.rows} for g in groups})
            md += [f"#### Average rank across problems (1 = lowest mean {section.reports.measure_label})", ""]
            md += [_table(["algorithm", "average rank"] + [g.name for g in groups],
                          [[k, f"{v:.2f}"] + [f"{group_ranks[g.name][k]:g}" for g in groups]
                           for k, v in sorted(avg.items(), key=lambda kv: kv[1])]), ""]
        across = _pairs_across(section, groups) if section.reports.pairs and len(groups) > 1 else []
        if across:
            md += [f"#### Pairs across problems ({section.reports.measure_label}, the runs of every problem pooled)", "",
                   _table(["A", "B", "mean A", "mean B", "margin (means)", "margin (medians)", "p", "p (Holm)",
                           "B lower in", "verdict"],
                          [[p["a"], p["b"], _fmt(p["mean_a"]), _fmt(p["mean_b"]), _fmt(p["margin_mean"]),
                            _fmt(p["margin_median"]), _fmt_p(p["p"]), _fmt_p(p["p_holm"]),
                            f"{p['b_lower_in']} of {p['problems']}", p["verdict"]] for p in across]), ""]
        if section.reports.baseline is not None and section.reports.tests:
            md += _baseline_markdown(section, groups)
        fried = None
        if not section.is_sweep and len(groups) > 1:
            fried = friedman({g.name: {r.row: r.stats["mean"] for r in g.rows} for g in groups}, section.reports.alpha)
        if fried is not None:
            md += _friedman_markdown(section, fried, out)
        ref_json = None
        if section.reference is not None:
            ref_md, ref_json = _reference_markdown(section, groups)
            md += ref_md
        claim_json = None
        if section.claim is not None:
            claim_md, claim_json = claim_markdown(section, groups)
            md += claim_md
        summary_lines.append(_summary_line(section, groups, n_runs, avg, ref_json))
        sec_json = {"name": section.name, "title": section.title, "runs_per_cell": n_runs,
                    "budget": section.termination.model_dump(), "seed": section.seed,
                    "groups": [], "average_ranks": avg, "friedman": fried, "reference": ref_json, "claim": claim_json,
                    "pairs_across": [{k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                                      for k, v in p.items()} for p in across]}
        for g in groups:
            rows_json = [_row_json(section, g, r, group_ranks[g.name][r.row]) for r in g.rows]
            sec_json["groups"].append({"name": g.name, "best": g.best, "figures": g.figures, "rows": rows_json,
                                       "pairs": [{k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                                                  for k, v in p.items()} for p in g.pairs]})
            csv_rows += rows_json
        sections_json.append(sec_json)
    if len(experiment.sections) > 1 or any(s.reference is not None for s in experiment.sections):
        md[head_at:head_at] = ["## Summary", "", *summary_lines, ""]
    md += _reproduce_markdown()
    summary = _finite_or_none({"experiment": experiment.name, "title": experiment.title, "sections": sections_json,
                               "invocation": invocation})
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1, allow_nan=False, default=str))
    write_text_atomic(out / "summary.csv", _csv(csv_rows))
    path = out / "REPORT.md"
    write_text_atomic(path, "\n".join(md).rstrip() + "\n")
    return path


def _tests_sentence(section: SectionSpec) -> str:
    if not section.reports.tests:
        return ""
    what = "algorithm" if not section.is_sweep else "value"
    against = f"{section.reports.baseline} (the baseline)" if section.reports.baseline else "the best (lowest mean)"
    return (f"Tests of each {what} against {against}: two-sided Wilcoxon rank-sum of the final costs (exact "
            f"up to {EXACT_UP_TO} runs) and, for the feasible shares, Fisher's exact test, each Holm-corrected "
            f"over the group, significance level {section.reports.alpha:g}; A12 is the probability that a run "
            f"of the row ends with a lower cost than a run of {against.split(' (')[0]} (0.5: no difference). "
            f"Feasible shares with Wilson 95% intervals.")


def _baseline_markdown(section: SectionSpec, groups: list[GroupReport]) -> list[str]:
    """Every row against the section's baseline on every problem, in one table and in words."""
    base, alpha = section.reports.baseline, section.reports.alpha
    labels = list(dict.fromkeys(r.row for g in groups for r in g.rows))
    table = []
    differs: dict[str, list[str]] = {}
    for label in labels:
        cells = [label]
        for g in groups:
            r = next((x for x in g.rows if x.row == label), None)
            if r is None:
                cells.append("–")
                continue
            share = "–" if r.feasible_share is None else f"{100 * r.feasible_share:.0f}%"
            if label == base:
                cells.append(f"{share}, {_fmt(r.stats['median'])}")
                continue
            cost_sig = r.p_holm < alpha
            feas_sig = r.p_feasible_holm < alpha
            mark = ("*" if cost_sig else "") + ("†" if feas_sig else "")
            cells.append(f"{share}, {_fmt(r.stats['median'])}, A12 {r.a12:.2f}{mark}")
            if cost_sig or feas_sig:
                what = []
                if cost_sig:
                    what.append(f"{'lower' if r.a12 > 0.5 else 'higher'} cost (A12 {r.a12:.2f}, Holm {_p_is(r.p_holm)})")
                if feas_sig:
                    b = next(x for x in g.rows if x.row == base)
                    what.append(f"feasible {100 * r.feasible_share:.0f}% vs {100 * b.feasible_share:.0f}% "
                                f"(Fisher, Holm {_p_is(r.p_feasible_holm)})")
                differs.setdefault(label, []).append(f"{g.title}: {', '.join(what)}")
        table.append(cells)
    md = [f"#### Every row against {base}", "",
          f"Feasible share, median final cost and A12 against {base} (the probability that a run of the row "
          f"ends lower than a run of {base}); * marks a Holm-corrected rank-sum p < {alpha:g}, † a "
          f"Holm-corrected Fisher p < {alpha:g} for the feasible share.", "",
          _table(["row"] + [g.title for g in groups], table), ""]
    if differs:
        md.append(f"Rows that differ significantly from {base}:")
        md += [f"- {label}: " + "; ".join(items) + "." for label, items in differs.items()]
        same = [label for label in labels if label != base and label not in differs]
        if same:
            md.append(f"- No significant difference on any problem: {', '.join(same)}.")
    else:
        md.append(f"No row differs significantly from {base} on any problem (at these numbers of runs).")
    return md + [""]


def _friedman_markdown(section: SectionSpec, fried: dict[str, Any], out: Path) -> list[str]:
    """The Friedman test over the section's problems and the critical-difference diagram."""
    from metaswarm.experiments.critical_difference import cliques, plot_critical_difference

    path = plot_critical_difference(fried["average_ranks"], fried["cd"],
                                    out / "figures" / section.name / "critical-difference.png",
                                    title=f"{section.title}: average ranks over {fried['problems']} problems")
    fig = str(path.relative_to(out))
    fried["figure"] = fig
    together = cliques(fried["average_ranks"], fried["cd"])
    apart = "; ".join(", ".join(g) for g in together) if together else "none"
    sig = "differ" if fried["p"] < section.reports.alpha else "do not differ significantly"
    return [f"Friedman test over the {fried['problems']} problems (mean final cost ranked within each problem): "
            f"χ² = {_fmt(fried['statistic'])}, {_p_is(fried['p'])}: the algorithms {sig} at {section.reports.alpha:g}. "
            f"Nemenyi critical difference of the average ranks: CD = {fried['cd']:.2f}; groups the test cannot "
            f"tell apart (joined by a bar): {apart}. With few problems the CD is wide: an honest limit of "
            f"{fried['problems']} blocks.", "", f"![critical-difference]({fig})", ""]


def _group_job(job) -> GroupReport:
    from metaswarm.registry import get_registry

    section, name, cells, by_cell, out = job
    return _group_report(section, name, cells, by_cell, Store(out), out, get_registry(),
                         lambda m: print(m, file=sys.stderr))


def _map_groups(jobs: list, workers: int, registry, warn, progress: bool | None = None) -> list[GroupReport]:
    from metaswarm.tools.progress import ProgressReport

    out: list[GroupReport] = []
    with ProgressReport(len(jobs), "tables", "report", mode="off" if progress is False else "auto") as bar:
        if workers <= 1 or len(jobs) <= 1:
            for s, n, c, b, o in jobs:
                out.append(_group_report(s, n, c, b, Store(o), o, registry, warn))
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


def _summary_line(section: SectionSpec, groups: list[GroupReport], n_runs: int, avg: dict[str, float],
                  ref_json: dict[str, Any] | None) -> str:
    if section.is_sweep:
        best = ", ".join(g.best for g in groups if g.best is not None)
    else:
        best = "; ".join(f"{g.title}: {g.best}" for g in groups if g.best is not None)
    line = f"- **{section.title}** ({n_runs} runs per cell). Lowest mean {section.reports.measure_label}: {best}."
    if avg:
        line += " Average ranks: " + ", ".join(f"{k} {v:.2f}" for k, v in sorted(avg.items(), key=lambda kv: kv[1])) + "."
    if ref_json and ref_json.get("summary"):
        s = ref_json["summary"]
        line += (f" Against {ref_json['title']}: same best algorithm on {s['same_best']} of {s['problems']} problem(s), "
                 f"{s['pairs_agreeing']} of {s['pairs']} pairwise orderings agree.")
    return line


def _finite_or_none(value: Any) -> Any:
    """``value`` with every NaN float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def _csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    fields = [k for k in (rows[0] if rows else {}) if k != "final_costs"]
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r[k] is None else r[k]) for k in fields})
    return buf.getvalue()


def _reference_markdown(section: SectionSpec, groups: list[GroupReport]) -> tuple[list[str], dict[str, Any]]:
    ref = section.reference
    stat = ref.statistic
    md = [f"#### Ours beside {ref.title}", ""]
    if ref.source:
        md += [f"Source: {ref.source}.", ""]
    by_name = {g.name: g for g in groups}
    algorithms = list(dict.fromkeys(a for row in ref.values.values() for a in row))
    head = ["problem", "values"] + algorithms
    table = []
    for p_label, row in ref.values.items():
        g = by_name.get(p_label)
        ours = {r.row: r.stats[stat] for r in g.rows} if g else {}
        table.append([p_label, ref.title] + [_fmt(row.get(a)) for a in algorithms])
        table.append(["", f"ours ({stat} of {g.rows[0].stats['n'] if g else 0} runs)"] + [_fmt(ours.get(a)) for a in algorithms])
    md += [_table(head, table), ""]
    out: dict[str, Any] = {"title": ref.title, "statistic": stat, "problems": {}}
    n_best = n_problems = n_agree = n_pairs = 0
    for p_label, row in ref.values.items():
        g = by_name.get(p_label)
        if g is None:
            continue
        ours = {r.row: r.stats[stat] for r in g.rows}
        costs = {r.row: r.costs for r in g.rows}
        tested = {frozenset((r.row, g.baseline)): r.p_holm for r in g.rows if g.baseline and r.row != g.baseline}
        lines, facts = compare_orderings(dict(row), ours, costs, section.reports.alpha, ref_name=ref.title,
                                         tested=tested)
        facts["reference"] = dict(row)
        facts["ours"] = {k: ours[k] for k in row if k in ours}
        out["problems"][p_label] = facts
        md += [f"**{p_label}.** " + lines[0], ""]
        md += lines[1:]
        md.append("")
        if facts["extra_tests"]:
            md += [f"Pairs the words above test that the table of {p_label} does not (rank-sum, Holm-corrected "
                   f"over these pairs):", ""]
            md += [_table(["pair", "p (rank-sum)", "p (Holm)", "A12 (first vs second)"],
                          [[f"{t['pair'][0]} vs {t['pair'][1]}", _fmt_p(t["p"]), _fmt_p(t["p_holm"]),
                            f"{t['a12']:.2f}"] for t in facts["extra_tests"]]), ""]
        n_problems += 1
        n_best += facts["same_best"]
        n_agree += facts["pairs_agreeing"]
        n_pairs += facts["pairs"]
    if ref.stand_in is not None and n_problems:
        stand_md, out["stand_in"] = _stand_in_markdown(ref, by_name)
        md += stand_md
    if n_problems:
        verdict = (f"In short: the best algorithm agrees with {ref.title} on {n_best} of {n_problems} problem(s); "
                   f"{n_agree} of {n_pairs} pairwise orderings agree (ours by {stat} final cost).")
        md += [verdict, ""]
        out["summary"] = {"same_best": n_best, "problems": n_problems, "pairs_agreeing": n_agree, "pairs": n_pairs}
    return md, out


def ordering_agreement(reference: dict[str, float], ours: dict[str, float]) -> dict[str, Any]:
    """Our ordering of the reference's labels, whether its best and worst are the reference's,
    and how many pairs are ordered alike (lower is better)."""
    labels = [k for k in reference if k in ours and math.isfinite(ours[k])]
    ref_order = sorted(labels, key=lambda k: reference[k])
    our_order = sorted(labels, key=lambda k: ours[k])
    pairs = [(a, b) for i, a in enumerate(labels) for b in labels[i + 1:]]
    agree = sum((reference[a] < reference[b]) == (ours[a] < ours[b]) for a, b in pairs)
    return {"our_order": our_order, "same_best": bool(labels) and ref_order[0] == our_order[0],
            "same_worst": bool(labels) and ref_order[-1] == our_order[-1], "pairs_agreeing": agree, "pairs": len(pairs)}


def _stand_in_markdown(ref, by_name: dict[str, GroupReport]) -> tuple[list[str], dict[str, Any]]:
    """The comparison with the reference repeated with each variant row in the stand-in's place."""
    stat, label = ref.statistic, ref.stand_in
    problems = [p for p in ref.values if p in by_name]
    variants = [r.row for r in by_name[problems[0]].rows if r.row == label or all(r.row not in row for row in ref.values.values())]
    table, data = [], {}
    for variant in variants:
        cells, data[variant] = [variant], {}
        for p_label in problems:
            ours = {r.row: r.stats[stat] for r in by_name[p_label].rows}
            if variant not in ours:
                cells.append("–")
                continue
            ours[label] = ours[variant]
            facts = ordering_agreement(dict(ref.values[p_label]), ours)
            data[variant][p_label] = facts
            cells.append(f"{' < '.join(facts['our_order'])} ({facts['pairs_agreeing']}/{facts['pairs']} pairs)")
        agree = sum(f["same_best"] for f in data[variant].values())
        cells.append(f"{agree} of {len(data[variant])}")
        table.append(cells)
    md = [f"**Each variant in {label}'s place.** Our ordering by {stat} final cost with the row in {label}'s "
          f"place, and the pairs ordered as in {ref.title}:", "",
          _table([f"in place of {label}"] + problems + [f"same best as {ref.title}"], table), ""]
    return md, data


def claim_markdown(section: SectionSpec, groups: list[GroupReport]) -> tuple[list[str], dict[str, Any]]:
    """Where a claim "``best`` has the lowest mean final cost" holds, in plain words: on each of
    its problems, against every other cell of the section (all problems share one cost), by mean
    final cost and the two-sided rank-sum test (not corrected; one line per comparison)."""
    claim = section.claim
    alpha = section.reports.alpha
    rows = [(g.name, r) for g in groups for r in g.rows]
    mine = [(p, r) for p, r in rows if r.row == claim.best and (claim.problem is None or p == claim.problem)]
    md = [f"#### {_upper_first(claim.title)}", ""]
    if claim.source:
        md += [f"Source: {claim.source}.", ""]
    out: dict[str, Any] = {"title": claim.title, "best": claim.best, "problems": {}}
    for p_label, r in mine:
        name = f"{claim.best} on {p_label}"
        others = sorted(((q, o) for q, o in rows if (q, o.row) != (p_label, r.row)), key=lambda qo: qo[1].stats["mean"])
        lower, worse, tied = [], [], []
        for q, o in others:
            p = rank_sum(r.costs, o.costs)
            entry = (f"{o.row} on {q}", o.stats["mean"], p)
            if not (p < alpha):
                tied.append(entry)
            elif o.stats["median"] < r.stats["median"]:
                lower.append(entry)
            else:
                worse.append(entry)
        rank = 1 + sum(1 for _, o in others if o.stats["mean"] < r.stats["mean"])
        if not lower and not tied:
            verdict = "holds"
        elif not lower:
            verdict = "holds in part"
        else:
            verdict = "does not hold"
        md.append(f"**{name}** ranks {rank} of {len(others) + 1} cells by mean final cost ({_fmt(r.stats['mean'])}): "
                  f"the claim {verdict}.")
        md.append("")
        if lower:
            md.append("- significantly lower: " + "; ".join(f"{n} (mean {_fmt(m)}, rank-sum {_p_is(p)})" for n, m, p in lower))
        if tied:
            md.append(f"- no significant difference at {alpha:g}: "
                      + "; ".join(f"{n} (mean {_fmt(m)}, rank-sum {_p_is(p)})" for n, m, p in tied))
        if worse:
            md.append("- significantly higher: " + "; ".join(f"{n} (mean {_fmt(m)})" for n, m, _ in worse))
        md.append("")
        out["problems"][p_label] = {"rank": rank, "cells": len(others) + 1, "verdict": verdict,
                                    "lower": [n for n, _, _ in lower], "no_difference": [n for n, _, _ in tied],
                                    "higher": [n for n, _, _ in worse]}
    return md, out


def _invocation_markdown(inv: dict[str, Any]) -> list[str]:
    md = []
    if inv.get("command"):
        md += [f"Made by `{inv['command']}`."]
    parts = []
    if "executed" in inv:
        parts.append(f"{inv['executed']} runs executed, {inv.get('reused', 0)} reused from earlier records"
                     + (f", {inv['shared']} shared between sections" if inv.get("shared") else ""))
    if inv.get("executor"):
        parts.append(f"on {inv['executor']}")
    if inv.get("run_seconds") is not None:
        parts.append(f"in {inv['run_seconds']:.1f} s wall time")
    if parts:
        md.append(" ".join(parts) + ".")
    if inv.get("redone_corrupt"):
        md.append(f"Redone because their records were corrupt: {', '.join(inv['redone_corrupt'])}.")
    return md + [""] if md else []


def _reproduce_markdown() -> list[str]:
    return [
        "## Re-running one run",
        "",
        "Every run's record (`records/…/run-NNNN.json`) holds its seed, a complete run spec "
        "(`run_spec`; save it as `run.json` and run `metaswarm run --config run.json`) and, for "
        "named algorithms, the equivalent `metaswarm run` command line (`command`). Either repeats "
        "the run alone with the same numbers. The best run of each cell is listed in `summary.json` "
        "(`best_run_record`, `best_run_seed`).",
        "",
    ]
