"""The verdict of each table: the order of its rows, its leader, and whether the leader is named
the winner; and the cells two sections share, so that their verdicts can be set side by side.

Rows are ordered by feasible share (where the problem reports feasibility), then by median final
cost: a mean, which one infeasible run with a huge cost can decide, takes no part. The leader is
named the winner only when it is significantly better than every other row of its table
(Holm-corrected rank-sum test of the final costs, or Fisher's exact test of the feasible
shares); at numbers of runs where no such test can reach significance, none is named.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from metaswarm.experiments.stats import fisher_share, holm, rank_sum, smallest_rank_sum_p, vd_a12
from metaswarm.experiments.store import Task
from metaswarm.experiments.report.model import LeaderTest, RowStats, SectionReport, SharedCells


def standing(row: RowStats) -> tuple[float, float, float]:
    """The sort key of a row, lower first: the highest feasible share (where the problem reports
    feasibility), then the fewest runs without a valid cost, then the lowest median final cost.
    A mean takes no part: one infeasible run with a huge cost moves a mean, not a median."""
    feasible = -row.feasible_share if row.feasible_share is not None else 0.0
    invalid = row.stats["n_invalid"] / max(1, len(row.costs))
    median = row.stats["median"] if math.isfinite(row.stats["median"]) else math.inf
    return feasible, invalid, median


def standing_ranks(rows: Sequence[RowStats]) -> dict[str, float]:
    """Rank of every row by :func:`standing` (1 = first); rows that stand alike share the average rank."""
    keys = {r.row: standing(r) for r in rows}
    order = sorted(keys.values())
    return {label: (order.index(key) + 1 + len(order) - order[::-1].index(key)) / 2 for label, key in keys.items()}


def compare_leader(rows: list[RowStats], leader: str, alpha: float) -> tuple[list[LeaderTest], float]:
    """The leader against every other row: the rank-sum test of the final costs and Fisher's
    exact test of the feasible shares, each Holm-corrected over the other rows. The leader
    beats a row when one of the two is significant in its favour and neither against it.
    Also returns the smallest Holm-corrected p these tests could reach at these numbers of runs
    (Holm's first step multiplies the smallest p by the number of rows tested): at or above
    ``alpha``, no winner can be named however the runs fall."""
    lead = next(r for r in rows if r.row == leader)
    others = [r for r in rows if r.row != leader]
    with_shares = lead.feasible_runs is not None
    ps = [rank_sum(lead.costs, r.costs) for r in others]
    fs = [fisher_share(lead.feasible_runs, len(lead.costs), r.feasible_runs, len(r.costs))
          if with_shares and r.feasible_runs is not None else math.nan for r in others]
    tests = []
    for r, q, fq in zip(others, holm(ps), holm(fs)):
        effect = vd_a12(lead.costs, r.costs)
        cost_better, cost_worse = q < alpha and effect > 0.5, q < alpha and effect < 0.5
        share_better = fq < alpha and lead.feasible_share > r.feasible_share
        share_worse = fq < alpha and lead.feasible_share < r.feasible_share
        loses = cost_worse or share_worse
        tests.append(LeaderTest(r.row, q, fq, effect, beats=(cost_better or share_better) and not loses, loses=loses))
    floors = [smallest_rank_sum_p(len(lead.costs), len(r.costs)) for r in others]
    if with_shares:
        floors += [fisher_share(len(lead.costs), len(lead.costs), 0, len(r.costs)) for r in others
                   if r.feasible_runs is not None]
    floors = [f for f in floors if not math.isnan(f)]
    smallest = min(1.0, len(others) * min(floors)) if floors else math.nan
    return tests, smallest


def link_shared_cells(sections: list[SectionReport], by_cell: dict[tuple[str, str, str], list[Task]]) -> None:
    """Note in every group the groups of other sections that run two or more of its cells (the
    same run keys, whatever their labels), so the report can say whether their verdicts agree."""
    where: dict[str, list[tuple[int, int, str]]] = {}
    for si, s in enumerate(sections):
        for gi, g in enumerate(s.groups):
            for r in g.rows:
                for t in by_cell.get((s.section.name, r.problem, r.algorithm), []):
                    where.setdefault(t.key, []).append((si, gi, r.row))
    for si, s in enumerate(sections):
        for g in s.groups:
            links: dict[tuple[int, int], dict[str, str]] = {}
            runs: dict[str, int] = {}
            for r in g.rows:
                tasks = by_cell.get((s.section.name, r.problem, r.algorithm), [])
                runs[r.row] = len(tasks)
                for t in tasks:
                    for sj, gj, there in where[t.key]:
                        if sj != si:
                            links.setdefault((sj, gj), {})[r.row] = there
            for (sj, gj), rows in links.items():
                if len(rows) < 2:
                    continue
                other = sections[sj].groups[gj]
                here_row = next(iter(rows))
                there_row = next(r for r in other.rows if r.row == rows[here_row])
                g.shared.append(SharedCells(
                    sections[sj].section.title, other.title, rows, runs[here_row], len(there_row.costs), other.winner,
                    [r.row for r in other.rows if r.row not in rows.values()]))
