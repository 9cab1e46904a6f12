"""Comparisons with what was published, computed (their words are in :mod:`.markdown`):
our ordering of each ``[reference]`` row against the published one, repeated with each variant
in a stand-in's place, and a ``[claim]`` that an algorithm is best: checked by the rank-sum
test against every other cell and ranked by feasible share, then median, never by a mean."""

from __future__ import annotations

import math
from typing import Any

from metaswarm.experiments.spec import SectionSpec
from metaswarm.experiments.stats import vd_a12, holm, rank_sum
from metaswarm.experiments.report.verdicts import standing
from metaswarm.experiments.report.model import (ClaimCheck, ClaimOnProblem, ExtraTest, GroupReport, OrderingComparison, ReferenceComparison,
                    StandInComparison)


def order_labels(reference: dict[str, float], ours: dict[str, float], costs: dict[str, list[float]], alpha: float,
                 ref_name: str = "the paper", tested: dict[frozenset, float] | None = None) -> OrderingComparison:
    """Two orderings (lower is better) over their common labels, compared pair by pair.

    Every p-value the comparison names is Holm-corrected and is the one a table shows: ``tested``
    maps a pair of labels to the p of the group's table (pairs with its baseline); the other
    pairs the words need (those ordered otherwise, and our best against the reference's) are
    tested here as one family, Holm-corrected over it (``extra_tests``).
    """
    tested = dict(tested or {})
    labels = [k for k in reference if k in ours and math.isfinite(ours[k])]
    ref_order = sorted(labels, key=lambda k: reference[k])
    our_order = sorted(labels, key=lambda k: ours[k])
    agree, disagree = [], []
    for i, a in enumerate(labels):
        for b in labels[i + 1:]:
            ref_lt = reference[a] < reference[b]
            (agree if ref_lt == (ours[a] < ours[b]) else disagree).append((a, b) if ref_lt else (b, a))
    same_best = bool(labels) and ref_order[0] == our_order[0]
    needed = [] if ref_order == our_order else disagree + ([] if same_best else [(ref_order[0], our_order[0])])
    extra = [pair for pair in dict.fromkeys(tuple(sorted(p)) for p in needed) if frozenset(pair) not in tested]
    raw = [rank_sum(costs[a], costs[b]) for a, b in extra]
    extra_tests = []
    for (a, b), p, q in zip(extra, raw, holm(raw)):
        tested[frozenset((a, b))] = q
        extra_tests.append(ExtraTest((a, b), p, q, vd_a12(costs[a], costs[b])))
    return OrderingComparison(ref_name, alpha, dict(reference), {k: ours[k] for k in reference if k in ours},
                              ref_order, our_order, same_best, bool(labels) and ref_order[-1] == our_order[-1],
                              agree, disagree, extra_tests, tested)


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


def compare_reference(section: SectionSpec, groups: list[GroupReport]) -> ReferenceComparison:
    """Our statistic beside the section's ``[reference]``, problem by problem."""
    ref = section.reference
    stat = ref.statistic
    by_name = {g.name: g for g in groups}
    present = [p for p in ref.values if p in by_name]
    ours = {p: {r.row: r.stats[stat] for r in by_name[p].rows} for p in present}
    problems = {}
    for p_label in present:
        g = by_name[p_label]
        tested = {frozenset((r.row, g.baseline)): r.p_holm for r in g.rows if g.baseline and r.row != g.baseline}
        problems[p_label] = order_labels(dict(ref.values[p_label]), ours[p_label], {r.row: r.costs for r in g.rows},
                                         section.reports.alpha, ref_name=ref.title, tested=tested)
    stand_in = _stand_in(ref, by_name, ours) if ref.stand_in is not None and present else None
    return ReferenceComparison(ref.title, ref.source, stat, {p: dict(v) for p, v in ref.values.items()}, ours,
                               {p: by_name[p].rows[0].stats["n"] for p in present}, problems, stand_in)


def _stand_in(ref, by_name: dict[str, GroupReport], ours_by_problem: dict[str, dict[str, float]]) -> StandInComparison:
    label = ref.stand_in
    problems = [p for p in ref.values if p in by_name]
    variants = [r.row for r in by_name[problems[0]].rows
                if r.row == label or all(r.row not in row for row in ref.values.values())]
    agreements: dict[str, dict[str, dict[str, Any]]] = {}
    for variant in variants:
        agreements[variant] = {}
        for p_label in problems:
            ours = dict(ours_by_problem[p_label])
            if variant in ours:
                ours[label] = ours[variant]
                agreements[variant][p_label] = ordering_agreement(dict(ref.values[p_label]), ours)
    return StandInComparison(label, problems, variants, agreements)


def check_claim(section: SectionSpec, groups: list[GroupReport]) -> ClaimCheck:
    """Whether ``best`` is best on each of its problems, against every other cell of the
    section (all problems share one cost): the two-sided rank-sum test (not corrected; one
    verdict per comparison) decides, the direction is that of the medians, and the rank is by
    feasible share, then median final cost (:func:`.verdicts.standing`)."""
    claim, alpha = section.claim, section.reports.alpha
    rows = [(g.name, r) for g in groups for r in g.rows]
    mine = [(p, r) for p, r in rows if r.row == claim.best and (claim.problem is None or p == claim.problem)]
    problems = {}
    for p_label, r in mine:
        others = sorted(((q, o) for q, o in rows if (q, o.row) != (p_label, r.row)), key=lambda qo: standing(qo[1]))
        lower, worse, tied = [], [], []
        for q, o in others:
            p = rank_sum(r.costs, o.costs)
            entry = (f"{o.row} on {q}", o.stats["median"], p)
            if not (p < alpha):
                tied.append(entry)
            elif o.stats["median"] < r.stats["median"]:
                lower.append(entry)
            else:
                worse.append(entry)
        rank = 1 + sum(1 for _, o in others if standing(o) < standing(r))
        verdict = "holds" if not lower and not tied else "holds in part" if not lower else "does not hold"
        problems[p_label] = ClaimOnProblem(f"{claim.best} on {p_label}", r.stats["median"], rank, len(others) + 1,
                                           verdict, lower, tied, worse)
    return ClaimCheck(claim.title, claim.source, claim.best, alpha, problems)
