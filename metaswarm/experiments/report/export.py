"""``summary.json`` and ``summary.csv``: the report model (:mod:`.model`) as data. One row of
the CSV per table row, with the fields of the JSON rows less the final costs; NaN is written as
``null`` (JSON) or an empty field (CSV)."""

from __future__ import annotations

import csv
import io
import json
import math
from typing import Any

from metaswarm.experiments.report.model import (ClaimCheck, ExperimentReport, FriedmanResult, GroupReport, LeaderTest, OrderingComparison,
                                                PairComparison, ReferenceComparison, RowStats, SectionReport, SharedCells)

#: Fields of summary.json/summary.csv that depend on the machine, not on the seeds.
TIMING_FIELDS = ("mean_time_s", "total_time_s", "mean_cpu_s", "total_cpu_s")


def _finite_or_none(value: Any) -> Any:
    """``value`` with every NaN float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def _finite(v: Any) -> Any:
    return None if isinstance(v, float) and not math.isfinite(v) else v


def _num(v: Any) -> Any:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def row_json(section_name: str, group: GroupReport, r: RowStats) -> dict[str, Any]:
    """One table row as data (a row of summary.csv, less ``final_costs``)."""
    return {
        "section": section_name, "group": group.name, "row": r.row, "problem": r.problem, "algorithm": r.algorithm,
        **{k: _num(v) for k, v in r.stats.items()},
        "mean_fes": r.mean_fes, "mean_iterations": r.mean_iterations, "unspent_fes": _num(r.unspent_fes),
        "mean_time_s": r.mean_time_s, "total_time_s": r.total_time_s,
        "mean_cpu_s": r.mean_cpu_s, "total_cpu_s": r.total_cpu_s,
        "feasible_share": r.feasible_share, "feasible_recheck_share": r.recheck_share,
        "feasible_ci_low": None if r.feasible_ci is None else _num(r.feasible_ci[0]),
        "feasible_ci_high": None if r.feasible_ci is None else _num(r.feasible_ci[1]),
        "baseline": group.baseline, "p_value": _num(r.p_value), "p_holm": _num(r.p_holm), "vd_a12": _num(r.vd_a12),
        "p_feasible": _num(r.p_feasible), "p_feasible_holm": _num(r.p_feasible_holm),
        **{f"{k}_share": v for k, v in r.shares.items()},
        "verdict": r.verdict, "rank": group.ranks[r.row], "winner": r.row == group.winner,
        "best_run_seed": r.best_seed, "best_run_record": r.best_record,
        "final_costs": [c if math.isfinite(c) else str(c) for c in r.costs],
    }


def pair_json(p: PairComparison) -> dict[str, Any]:
    out = {"a": p.a, "b": p.b, "mean_a": p.mean_a, "mean_b": p.mean_b, "margin_mean": p.margin_mean,
           "margin_median": p.margin_median, "p": p.p}
    if p.pooled:
        out.update(b_lower_in=p.b_lower_in, problems=p.problems)
    out.update(p_holm=p.p_holm, verdict=p.verdict)
    return {k: _finite(v) for k, v in out.items()}


def friedman_json(f: FriedmanResult) -> dict[str, Any]:
    return {"labels": f.labels, "average_ranks": f.average_ranks, "statistic": f.statistic, "p": f.p, "cd": f.cd,
            "problems": f.problems, "alpha": f.alpha, "figure": f.figure}


def ordering_facts(c: OrderingComparison) -> dict[str, Any]:
    """The facts of an ordering comparison: orders, agreement counts, the extra tests."""
    return {"reference_order": c.reference_order, "our_order": c.our_order, "same_best": c.same_best,
            "same_worst": c.same_worst, "pairs_agreeing": c.pairs_agreeing, "pairs": c.pairs,
            "identical": c.identical,
            "extra_tests": [{"pair": list(t.pair), "p": t.p, "p_holm": t.p_holm, "vd_a12": t.vd_a12} for t in c.extra_tests]}


def reference_json(ref: ReferenceComparison) -> dict[str, Any]:
    out: dict[str, Any] = {"title": ref.title, "statistic": ref.statistic, "problems": {
        p: {**ordering_facts(c), "reference": c.reference, "ours": c.ours} for p, c in ref.problems.items()}}
    if ref.stand_in is not None:
        out["stand_in"] = ref.stand_in.agreements
    if ref.summary:
        out["summary"] = ref.summary
    return out


def claim_json(claim: ClaimCheck) -> dict[str, Any]:
    return {"title": claim.title, "best": claim.best, "problems": {
        p: {"rank": c.rank, "cells": c.cells, "verdict": c.verdict, "lower": [n for n, _, _ in c.lower],
            "no_difference": [n for n, _, _ in c.tied], "higher": [n for n, _, _ in c.higher]}
        for p, c in claim.problems.items()}}


def leader_test_json(t: LeaderTest) -> dict[str, Any]:
    return {"row": t.row, "p_holm": _num(t.p_holm), "p_feasible_holm": _num(t.p_feasible_holm),
            "vd_a12": _num(t.vd_a12), "beats": t.beats, "loses": t.loses}


def shared_json(sh: SharedCells) -> dict[str, Any]:
    return {"section": sh.section, "group": sh.group, "rows": sh.rows, "runs_here": sh.runs_here,
            "runs_there": sh.runs_there, "runs_in_common": sh.runs_in_common, "winner_there": sh.winner_there,
            "other_rows_there": sh.other_rows_there}


def group_json(section_name: str, g: GroupReport) -> dict[str, Any]:
    """One table: its rows, its leader (``best``: first by feasible share, then median), its winner
    (``None`` unless significantly better than every other row), the tests that decide it."""
    return {"name": g.name, "best": g.best, "winner": g.winner, "smallest_possible_p_holm": _num(g.smallest_p),
            "leader_tests": [leader_test_json(t) for t in g.leader_tests], "figures": g.figures,
            "rows": [row_json(section_name, g, r) for r in g.rows],
            "pairs": [pair_json(p) for p in g.pairs], "shared_cells": [shared_json(sh) for sh in g.shared]}


def section_json(s: SectionReport) -> dict[str, Any]:
    section = s.section
    return {"name": section.name, "title": section.title, "runs_per_cell": s.runs_per_cell,
            "full_runs_per_cell": s.full_runs, "quick": s.quick, "can_name_winners": s.can_name_winners,
            "budget": section.termination.model_dump(), "seed": section.seed,
            "groups": [group_json(section.name, g) for g in s.groups],
            "average_ranks": s.average_ranks, "friedman": None if s.friedman is None else friedman_json(s.friedman),
            "reference": None if s.reference is None else reference_json(s.reference),
            "claim": None if s.claim is None else claim_json(s.claim),
            "pairs_across": [pair_json(p) for p in s.pairs_across]}


def summary_data(report: ExperimentReport) -> dict[str, Any]:
    """The content of summary.json."""
    return _finite_or_none({"experiment": report.name, "title": report.title, "mode": report.mode,
                            "sections": [section_json(s) for s in report.sections], "invocation": report.invocation})


def render_json(report: ExperimentReport) -> str:
    return json.dumps(summary_data(report), indent=1, allow_nan=False, default=str)


def render_csv(report: ExperimentReport) -> str:
    """summary.csv: every table row, its fields as in summary.json less ``final_costs``."""
    rows = [row_json(s.section.name, g, r) for s in report.sections for g in s.groups for r in g.rows]
    buf = io.StringIO()
    fields = [k for k in (rows[0] if rows else {}) if k != "final_costs"]
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r[k] is None else r[k]) for k in fields})
    return buf.getvalue()
