"""``REPORT.md``: the report model (:mod:`.model`) in tables and plain words. Every number here
is one of the model's, formatted; nothing is computed but sums of counts for a sentence.

One module because REPORT.md is one document: its sections share the table and number formats, and splitting it would scatter one page's layout.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from metaswarm.experiments.spec import SectionSpec, base_row
from metaswarm.experiments.stats import EXACT_UP_TO, effect_words
from metaswarm.experiments.report.model import (ClaimCheck, ExperimentReport, FriedmanResult, GroupReport, OrderingComparison, PairComparison,
                    ReferenceComparison, RowStats, SectionReport, StandInComparison)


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


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    line = "| " + " | ".join(headers) + " |"
    sep = "|" + "|".join("---" if i == 0 else "---:" for i in range(len(headers))) + "|"
    body = ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join([line, sep, *body])


# ------------------------------------------------------------------------------------- the experiment
def render_markdown(report: ExperimentReport) -> str:
    """The text of ``REPORT.md``."""
    md: list[str] = [f"# {report.title}", "", *_mode_markdown(report)]
    if report.description:
        md += [report.description.strip(), ""]
    md += _invocation_markdown(report.invocation)
    if report.show_summary:
        md += ["## Summary", "", *(_summary_line(s) for s in report.sections), ""]
    for s in report.sections:
        md += _section_markdown(report, s)
    md += _reproduce_markdown()
    return "\n".join(md).rstrip() + "\n"


def _mode_markdown(report: ExperimentReport) -> list[str]:
    """The banner at the top: a quick or a full report, what a quick one cannot show, and when a
    winner is named."""
    runs = "; ".join(f"{s.section.title}: {s.runs_per_cell}" + (f" of {s.full_runs}" if s.quick else "")
                     for s in report.sections)
    if not report.quick:
        md = [f"**Full report**: every section ran its full number of runs per cell ({runs})."]
    else:
        md = [f"**Quick report**: fewer runs per cell than the full report ({runs}). It shows whether "
              f"everything runs and roughly where the costs lie; it cannot show which algorithm is best "
              f"unless the difference is large."]
        blind = [s for s in report.sections if s.compares and not s.can_name_winners]
        for n in sorted({s.runs_per_cell for s in blind}):
            titles = [s.section.title for s in blind if s.runs_per_cell == n]
            alpha = ", ".join(dict.fromkeys(f"{s.section.reports.alpha:g}" for s in blind if s.runs_per_cell == n))
            where = "anywhere" if len(titles) == len(report.sections) else "in " + "; ".join(titles)
            md.append(f"With {n} runs per cell no test can reach significance at {alpha}: no winner is named {where}.")
        if any(s.can_name_winners for s in report.sections if s.quick):
            md.append("Where a test can reach significance, a table that names no winner may still have one "
                      "that the full number of runs would show.")
    md.append("A winner is named only where it is significantly better than every other row of its table "
              "(Holm-corrected rank-sum test of the final costs, or Fisher's exact test of the feasible shares). "
              "Rows are ordered by feasible share, then by median final cost, never by a mean.")
    return md + [""]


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


def _summary_line(s: SectionReport) -> str:
    section, groups = s.section, s.groups
    runs = f"{s.runs_per_cell} runs per cell" + (f", quick: the full report has {s.full_runs}" if s.quick else "")
    line = f"- **{section.title}** ({runs})."
    compared = [g for g in groups if len(g.rows) > 1]
    if s.compares and not s.can_name_winners:
        line += " No winner named: no test can reach significance at these numbers of runs."
    elif compared:
        line += " Winner: " + "; ".join(f"{g.title}: {g.winner or 'none'}" for g in compared) + "."
    if s.average_ranks:
        line += " Average ranks (feasible share, then median): " + ", ".join(f"{k} {v:.2f}" for k, v in sorted(s.average_ranks.items(),
                                                                                 key=lambda kv: kv[1])) + "."
    summary = s.reference.summary if s.reference is not None else None
    if summary:
        line += (f" Against {s.reference.title}: same best algorithm on {summary['same_best']} of "
                 f"{summary['problems']} problem(s), {summary['pairs_agreeing']} of {summary['pairs']} pairwise "
                 f"orderings agree.")
    return line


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


# ------------------------------------------------------------------------------------- a section
def _section_markdown(report: ExperimentReport, s: SectionReport) -> list[str]:
    section, groups = s.section, s.groups
    md: list[str] = []
    if len(report.sections) > 1 or section.title != report.title:
        md += [f"## {section.title}", ""]
    if section.description and section.description != report.description:
        md += [section.description.strip(), ""]
    md += [f"{s.runs_per_cell} runs per cell; budget: {_budget(section)}; base seed {section.seed}; "
           f"CPU time of the runs {s.cpu_s:.3g} s. "
           + ("Final cost = best cost found in a run. " if section.reports.measure is None else
              f"Compared: the metric {section.reports.measure} of each run. ") + _tests_sentence(section), ""]
    md += s.feasible_notes
    md += [""] if md[-1] != "" else []
    for g in groups:
        md += _group_markdown(section, g, s.show_feasible, s.show_unspent)
    if s.average_ranks:
        md += [f"#### Average rank across problems (1 = first by {_criterion(section, s.show_feasible)})", ""]
        md += [_table(["algorithm", "average rank"] + [g.name for g in groups],
                      [[k, f"{v:.2f}"] + [f"{g.ranks[k]:g}" for g in groups]
                       for k, v in sorted(s.average_ranks.items(), key=lambda kv: kv[1])]), ""]
    if s.pairs_across:
        md += [f"#### Pairs across problems ({section.reports.measure_label}, the runs of every problem pooled)", "",
               _table(["A", "B", "mean A", "mean B", "margin (means)", "margin (medians)", "p", "p (Holm)",
                       "B lower in", "verdict"], [_pair_cells(p) for p in s.pairs_across]), ""]
    if section.reports.baseline is not None and section.reports.tests:
        md += _baseline_markdown(section, groups)
    if s.friedman is not None:
        md += _friedman_markdown(section, s.friedman)
    if s.reference is not None:
        md += _reference_markdown(s.reference)
    if s.claim is not None:
        md += claim_lines(s.claim)
    return md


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


def _tests_sentence(section: SectionSpec) -> str:
    if not section.reports.tests:
        return ""
    what = "algorithm" if not section.is_sweep else "value"
    against = f"{section.reports.baseline} (the baseline)" if section.reports.baseline else "the leader (lowest median)"
    return (f"Tests of each {what} against {against}: two-sided Wilcoxon rank-sum of the final costs (exact "
            f"up to {EXACT_UP_TO} runs) and, for the feasible shares, Fisher's exact test, each Holm-corrected "
            f"over the group, significance level {section.reports.alpha:g}; the Vargha–Delaney A12 (VD A12) is the probability that a run "
            f"of the row ends with a lower cost than a run of {against.split(' (')[0]} (0.5: no difference). "
            f"Feasible shares with Wilson 95% intervals.")


# ------------------------------------------------------------------------------------- a group's table
def _group_markdown(section: SectionSpec, g: GroupReport, show_feasible: bool, show_unspent: bool) -> list[str]:
    md = [f"#### {g.title}", ""]
    head = ["algorithm" if not section.is_sweep else "value", "runs", "mean", "std", "median", "best", "worst",
            "mean FEs"]
    if show_unspent:
        head.append("unspent FEs")
    head += ["mean time (s)", "mean CPU (s)"]
    tests = section.reports.tests and len(g.rows) > 1 and g.baseline is not None
    against = "baseline" if section.reports.baseline is not None else "leader"
    show_recheck = show_feasible and any(r.recheck_share is not None for r in g.rows)
    if show_feasible:
        head.append("feasible (95% CI)")
        if show_recheck:
            head.append("re-check")
        if tests:
            head.append(f"p feasible (Fisher vs {against}, Holm)")
    head += list(section.reports.shares)
    if tests:
        head += [f"p (rank-sum vs {against})", "p (Holm)", f"Vargha–Delaney A12 vs {against}", "verdict"]
    rows = [_row_cells(section, g, r, show_feasible, show_unspent, show_recheck, tests) for r in g.rows]
    md += [_table(head, rows), ""]
    if g.pairs:
        md += [f"Pairs ({section.reports.measure_label}; margin = A − B; two-sided rank-sum, Holm-corrected over the "
               f"pairs):", "",
               _table(["A", "B", "mean A", "mean B", "margin (means)", "margin (medians)", "p", "p (Holm)", "verdict"],
                      [_pair_cells(p) for p in g.pairs]), ""]
    md += _verdict_lines(section, g, show_feasible)
    for fig in g.figures:
        md.append(f"![{Path(fig).stem}]({fig})")
    if g.figures:
        md.append("")
    md += [f"- {n}" for n in g.notes]
    if g.notes:
        md.append("")
    return md


def _criterion(section: SectionSpec, show_feasible: bool) -> str:
    median = f"median {section.reports.measure_label}"
    return f"feasible share, then {median}" if show_feasible else median


def _verdict_lines(section: SectionSpec, g: GroupReport, show_feasible: bool) -> list[str]:
    """The table's one verdict: its winner, or why none is named; then the same cells elsewhere."""
    if len(g.rows) < 2 or g.best is None:
        return []
    criterion, alpha = _criterion(section, show_feasible), g.alpha
    if g.winner is not None:
        line = (f"**Verdict: {g.winner} is best** (first by {criterion}, and significantly better than every "
                f"other row: Holm-corrected, at {alpha:g}).")
    elif not g.smallest_p < alpha:
        line = (f"**Verdict: no winner is named.** At these numbers of runs no test can reach significance at "
                f"{alpha:g} (the smallest Holm-corrected p possible is {_fmt_p(g.smallest_p)}). "
                f"First by {criterion}: {g.best}, which these runs cannot tell from chance.")
    else:
        untold = [t.row for t in g.leader_tests if not t.beats]
        worse = [t.row for t in g.leader_tests if t.loses]
        line = (f"**Verdict: no winner is named.** {g.best} is first by {criterion} but does not differ "
                f"significantly in its favour from {', '.join(untold)} (Holm-corrected, at {alpha:g})"
                + (f"; it is significantly worse than {', '.join(worse)} on the other measure" if worse else "") + ".")
    return [line, "", *_shared_lines(g)]


def _shared_lines(g: GroupReport) -> list[str]:
    """Whether the verdict of a group that runs the same cells agrees, and why not if not."""
    md = []
    for sh in g.shared:
        back = {there: here for here, there in sh.rows.items()}
        there_winner = None if sh.winner_there is None else back.get(sh.winner_there, sh.winner_there)
        cells = ", ".join(here if here == there else f"{here} ({there} there)" for here, there in sh.rows.items())
        line = (f"The cells {cells} are also in {sh.section}, {sh.group}, with {sh.runs_there} runs per cell "
                f"({sh.runs_in_common} of them the same runs as here).")
        said = {None: "no winner"}
        if there_winner == g.winner:
            line += f" Its verdict is the same: {said.get(g.winner, g.winner)}."
        else:
            reasons = []
            if sh.runs_there != sh.runs_here:
                reasons.append(f"{sh.runs_there} runs per cell there against {sh.runs_here} here")
            if sh.other_rows_there:
                reasons.append(f"it also compares {', '.join(sh.other_rows_there)}")
            mine = [r.row for r in g.rows if r.row not in sh.rows]
            if mine:
                reasons.append(f"this table also compares {', '.join(mine)}")
            line += (f" Its verdict ({said.get(there_winner, there_winner)}) differs from this one "
                     f"({said.get(g.winner, g.winner)}) because the two rest on different data: "
                     f"{'; '.join(reasons) or 'a different significance level'}.")
        md += [line, ""]
    return md


def _row_cells(section: SectionSpec, g: GroupReport, r: RowStats, show_feasible: bool, show_unspent: bool,
               show_recheck: bool, tests: bool) -> list[str]:
    name = f"**{r.row}**" if r.row == g.winner else r.row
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
                  "" if is_base else f"{r.vd_a12:.2f} ({effect_words(r.vd_a12)})" if not math.isnan(r.vd_a12) else "–",
                  r.verdict]
    return cells


def _pair_cells(p: PairComparison) -> list[str]:
    cells = [p.a, p.b, _fmt(p.mean_a), _fmt(p.mean_b), _fmt(p.margin_mean), _fmt(p.margin_median), _fmt_p(p.p),
             _fmt_p(p.p_holm)]
    return cells + ([f"{p.b_lower_in} of {p.problems}"] if p.pooled else []) + [p.verdict]


def _share(r: RowStats) -> str:
    """``90% (74–97%)``: the feasible share with its Wilson 95 % interval."""
    if r.feasible_share is None:
        return "–"
    lo, hi = r.feasible_ci
    return f"{100 * r.feasible_share:.0f}% ({100 * lo:.0f}–{100 * hi:.0f}%)"


def _base_row(section: SectionSpec, g: GroupReport) -> str:
    return base_row(section, g.name)


# ------------------------------------------------------------------------------------- across the groups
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
            cells.append(f"{share}, {_fmt(r.stats['median'])}, VD A12 {r.vd_a12:.2f}{mark}")
            if cost_sig or feas_sig:
                what = []
                if cost_sig:
                    what.append(f"{'lower' if r.vd_a12 > 0.5 else 'higher'} cost (VD A12 {r.vd_a12:.2f}, Holm {_p_is(r.p_holm)})")
                if feas_sig:
                    b = next(x for x in g.rows if x.row == base)
                    what.append(f"feasible {100 * r.feasible_share:.0f}% vs {100 * b.feasible_share:.0f}% "
                                f"(Fisher, Holm {_p_is(r.p_feasible_holm)})")
                differs.setdefault(label, []).append(f"{g.title}: {', '.join(what)}")
        table.append(cells)
    md = [f"#### Every row against {base}", "",
          f"Feasible share, median final cost and the Vargha–Delaney A12 (VD A12) against {base} (the probability that a run of the row "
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


def _friedman_markdown(section: SectionSpec, fried: FriedmanResult) -> list[str]:
    """The Friedman test over the section's problems and the critical-difference diagram."""
    apart = "; ".join(", ".join(g) for g in fried.cliques) if fried.cliques else "none"
    sig = "differ" if fried.p < section.reports.alpha else "do not differ significantly"
    return [f"Friedman test over the {fried.problems} problems (rows ranked within each problem by feasible "
            f"share, then median): "
            f"χ² = {_fmt(fried.statistic)}, {_p_is(fried.p)}: the algorithms {sig} at {section.reports.alpha:g}. "
            f"Nemenyi critical difference of the average ranks: CD = {fried.cd:.2f}; groups the test cannot "
            f"tell apart (joined by a bar): {apart}. With few problems the CD is wide: an honest limit of "
            f"{fried.problems} blocks.", "", f"![critical-difference]({fried.figure})", ""]


# ------------------------------------------------------------------------------------- what was published
def ordering_lines(c: OrderingComparison) -> list[str]:
    """The comparison of two orderings in plain words; every p is Holm-corrected and the one a table shows."""
    ref_name, alpha = c.ref_name, c.alpha
    ref_order, our_order = c.reference_order, c.our_order
    lines = [f"{_upper_first(ref_name)}: {' < '.join(ref_order)}; ours: {' < '.join(our_order)}."]

    def sig(a: str, b: str) -> str:
        q = c.tested.get(frozenset((a, b)), math.nan)
        word = "significant" if q < alpha else "not significant" if not math.isnan(q) else "untested"
        return f"Holm-corrected rank-sum {_p_is(q)}, {word}"

    if c.identical:
        lines.append("The ordering agrees fully.")
        return lines
    if c.same_best:
        lines.append(f"Both have {ref_order[0]} lowest.")
    else:
        lines.append(f"{_upper_first(ref_name)} has {ref_order[0]} lowest; our lowest is {our_order[0]} "
                     f"({sig(our_order[0], ref_order[0])} at {alpha:g}).")
    if c.same_worst:
        lines.append(f"Both have {ref_order[-1]} highest.")
    else:
        lines.append(f"{_upper_first(ref_name)} has {ref_order[-1]} highest; our highest is {our_order[-1]}.")
    lines.append(f"{c.pairs_agreeing} of {c.pairs} pairs are ordered as in {ref_name}.")
    for lo, hi in c.disagree:
        lines.append(f"- {lo} vs {hi}: {ref_name} has {lo} lower ({_fmt(c.reference[lo])} vs {_fmt(c.reference[hi])}); "
                     f"we find {hi} lower ({_fmt(c.ours[hi])} vs {_fmt(c.ours[lo])}; {sig(lo, hi)}).")
    return lines


def _reference_markdown(ref: ReferenceComparison) -> list[str]:
    stat = ref.statistic
    md = [f"#### Ours beside {ref.title}", ""]
    if ref.source:
        md += [f"Source: {ref.source}.", ""]
    algorithms = list(dict.fromkeys(a for row in ref.values.values() for a in row))
    table = []
    for p_label, row in ref.values.items():
        ours = ref.ours.get(p_label, {})
        table.append([p_label, ref.title] + [_fmt(row.get(a)) for a in algorithms])
        table.append(["", f"ours ({stat} of {ref.runs.get(p_label, 0)} runs)"] + [_fmt(ours.get(a)) for a in algorithms])
    md += [_table(["problem", "values"] + algorithms, table), ""]
    for p_label, c in ref.problems.items():
        lines = ordering_lines(c)
        md += [f"**{p_label}.** " + lines[0], "", *lines[1:], ""]
        if c.extra_tests:
            md += [f"Pairs the words above test that the table of {p_label} does not (rank-sum, Holm-corrected "
                   f"over these pairs):", ""]
            md += [_table(["pair", "p (rank-sum)", "p (Holm)", "Vargha–Delaney A12 (first vs second)"],
                          [[f"{t.pair[0]} vs {t.pair[1]}", _fmt_p(t.p), _fmt_p(t.p_holm), f"{t.vd_a12:.2f}"]
                           for t in c.extra_tests]), ""]
    if ref.stand_in is not None:
        md += _stand_in_markdown(ref, ref.stand_in)
    summary = ref.summary
    if summary:
        md += [f"In short: the best algorithm agrees with {ref.title} on {summary['same_best']} of "
               f"{summary['problems']} problem(s); {summary['pairs_agreeing']} of {summary['pairs']} pairwise "
               f"orderings agree (ours by {stat} final cost).", ""]
    return md


def _stand_in_markdown(ref: ReferenceComparison, s: StandInComparison) -> list[str]:
    """The comparison with the reference repeated with each variant row in the stand-in's place."""
    table = []
    for variant in s.variants:
        facts = s.agreements[variant]
        cells = [variant] + [f"{' < '.join(facts[p]['our_order'])} ({facts[p]['pairs_agreeing']}/{facts[p]['pairs']} "
                             f"pairs)" if p in facts else "–" for p in s.problems]
        cells.append(f"{sum(f['same_best'] for f in facts.values())} of {len(facts)}")
        table.append(cells)
    return [f"**Each variant in {s.label}'s place.** Our ordering by {ref.statistic} final cost with the row in "
            f"{s.label}'s place, and the pairs ordered as in {ref.title}:", "",
            _table([f"in place of {s.label}"] + s.problems + [f"same best as {ref.title}"], table), ""]


def claim_lines(claim: ClaimCheck) -> list[str]:
    """Where a claim holds, in plain words: one line per comparison."""
    md = [f"#### {_upper_first(claim.title)}", ""]
    if claim.source:
        md += [f"Source: {claim.source}.", ""]
    for c in claim.problems.values():
        md += [f"**{c.name}** ranks {c.rank} of {c.cells} cells by feasible share, then median final cost "
               f"(median {_fmt(c.median)}): the claim {c.verdict}.", ""]
        if c.lower:
            md.append("- significantly lower: " + "; ".join(f"{n} (median {_fmt(m)}, rank-sum {_p_is(p)})"
                                                             for n, m, p in c.lower))
        if c.tied:
            md.append(f"- no significant difference at {claim.alpha:g}: "
                      + "; ".join(f"{n} (median {_fmt(m)}, rank-sum {_p_is(p)})" for n, m, p in c.tied))
        if c.higher:
            md.append("- significantly higher: " + "; ".join(f"{n} (median {_fmt(m)})" for n, m, _ in c.higher))
        md.append("")
    return md
