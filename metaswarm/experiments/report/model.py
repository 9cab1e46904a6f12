"""The report of an experiment as data: computed once (:mod:`.compute`), then rendered as
``REPORT.md`` (:mod:`.markdown`), ``summary.json`` and ``summary.csv`` (:mod:`.export`) and
drawn as figures (:mod:`.figures`). Nothing here computes or formats.

An :class:`ExperimentReport` holds one :class:`SectionReport` per section; a section holds its
groups of cells (a problem of a comparison; a swept parameter of a sweep) as
:class:`GroupReport`, each with one :class:`RowStats` per cell: the statistics of its final
costs, its feasible share with the Wilson interval, and the tests against the group's
baseline (rank-sum and Fisher, Holm-corrected, with the Vargha–Delaney effect size). A section
also holds the average ranks and the Friedman test across problems, the pairs of
``[reports] pairs``, the comparison with a ``[reference]`` and the check of a ``[claim]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from metaswarm.experiments.spec import SectionSpec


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
    vd_a12: float = math.nan
    p_feasible: float = math.nan
    p_feasible_holm: float = math.nan
    verdict: str = ""


@dataclass
class PairComparison:
    """Two rows of ``[reports] pairs``: their means, the margins A − B of the means and of the
    medians, the two-sided rank-sum p and its Holm correction over the pairs. Pooled over the
    problems of a section, also in how many problems B's mean is lower (``b_lower_in``)."""

    a: str
    b: str
    mean_a: float
    mean_b: float
    margin_mean: float
    margin_median: float
    p: float
    p_holm: float = math.nan
    verdict: str = ""
    b_lower_in: int | None = None
    problems: int | None = None

    @property
    def pooled(self) -> bool:
        return self.problems is not None


@dataclass
class LeaderTest:
    """The group's leader against one other row: the rank-sum p of the final costs and Fisher's p
    of the feasible shares, each Holm-corrected over the other rows of the group, the
    Vargha–Delaney effect size (leader vs row), and whether the leader is significantly better
    (``beats``) or significantly worse (``loses``) on either."""

    row: str
    p_holm: float
    p_feasible_holm: float
    vd_a12: float
    beats: bool
    loses: bool


@dataclass
class SharedCells:
    """Cells of a group that a group of another section runs too (the same run keys): the rows
    in common (``rows`` maps this group's label to that group's), the runs per cell on each side
    and the other group's verdict."""

    section: str
    group: str
    rows: dict[str, str]
    runs_here: int
    runs_there: int
    winner_there: str | None
    other_rows_there: list[str]

    @property
    def runs_in_common(self) -> int:
        return min(self.runs_here, self.runs_there)


@dataclass
class GroupReport:
    """One table: the rows of a group, its leader (highest feasible share, then lowest median
    final cost), its winner (the leader, if it is significantly better than every other row;
    else ``None``), the row tested against."""

    name: str
    title: str
    rows: list[RowStats]
    #: the leader: first by feasible share (where known), then by median final cost; never by a mean
    best: str | None
    baseline: str | None = None
    figures: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    pairs: list[PairComparison] = field(default_factory=list)
    #: rank of every row by feasible share, then median (1 = first), as the average-rank table shows them
    ranks: dict[str, float] = field(default_factory=dict)
    #: the leader, when it is significantly better than every other row (Holm-corrected); else None
    winner: str | None = None
    #: the leader against every other row, the tests the winner is named by
    leader_tests: list[LeaderTest] = field(default_factory=list)
    #: the smallest Holm-corrected p the leader's tests could reach at these numbers of runs
    smallest_p: float = math.nan
    alpha: float = 0.05
    #: the same cells in groups of other sections
    shared: list[SharedCells] = field(default_factory=list)
    #: convergence bands (median and quartiles over runs) against iterations and against FEs
    bands_iterations: dict[str, Any] = field(default_factory=dict, repr=False)
    bands_evaluations: dict[str, Any] = field(default_factory=dict, repr=False)


@dataclass
class FriedmanResult:
    """The Friedman test over the problems of a section and the Nemenyi critical difference."""

    labels: list[str]
    average_ranks: dict[str, float]
    statistic: float
    p: float
    cd: float
    problems: int
    alpha: float
    #: runs of labels (in rank order) no test at this level tells apart
    cliques: list[list[str]] = field(default_factory=list)
    #: the critical-difference diagram, relative to the report's folder
    figure: str | None = None


@dataclass
class ExtraTest:
    """A pair an ordering comparison names that its group's table does not test."""

    pair: tuple[str, str]
    p: float
    p_holm: float
    vd_a12: float


@dataclass
class OrderingComparison:
    """Our ordering of the labels of a published row against its ordering (lower is better)."""

    ref_name: str
    alpha: float
    reference: dict[str, float]
    ours: dict[str, float]
    reference_order: list[str]
    our_order: list[str]
    same_best: bool
    same_worst: bool
    #: the pairs ordered alike and the pairs ordered otherwise, each as (reference's lower, higher)
    agree: list[tuple[str, str]]
    disagree: list[tuple[str, str]]
    extra_tests: list[ExtraTest]
    #: Holm-corrected rank-sum p of every pair the words name (the table's, or the extra tests')
    tested: dict[frozenset, float]

    @property
    def pairs_agreeing(self) -> int:
        return len(self.agree)

    @property
    def pairs(self) -> int:
        return len(self.agree) + len(self.disagree)

    @property
    def identical(self) -> bool:
        return self.reference_order == self.our_order


@dataclass
class StandInComparison:
    """The comparison with a reference repeated with each variant row in the stand-in's place:
    ``agreements[variant][problem]`` is :func:`~.compute.ordering_agreement`'s facts."""

    label: str
    problems: list[str]
    variants: list[str]
    agreements: dict[str, dict[str, dict[str, Any]]]


@dataclass
class ReferenceComparison:
    """Our table beside a published one, problem by problem."""

    title: str
    source: str
    statistic: str
    #: the published table, problem → algorithm → value
    values: dict[str, dict[str, float]]
    #: our statistic of every row of each problem the section has, and its number of runs
    ours: dict[str, dict[str, float]]
    runs: dict[str, int]
    problems: dict[str, OrderingComparison]
    stand_in: StandInComparison | None = None

    @property
    def summary(self) -> dict[str, int] | None:
        if not self.problems:
            return None
        c = self.problems.values()
        return {"same_best": sum(x.same_best for x in c), "problems": len(self.problems),
                "pairs_agreeing": sum(x.pairs_agreeing for x in c), "pairs": sum(x.pairs for x in c)}


@dataclass
class ClaimOnProblem:
    """The claimed best cell on one problem against every other cell of the section:
    ``lower``/``tied``/``higher`` hold ``(cell, median, rank-sum p)``; ``rank`` is by feasible
    share, then median."""

    name: str
    median: float
    rank: int
    cells: int
    verdict: str
    lower: list[tuple[str, float, float]]
    tied: list[tuple[str, float, float]]
    higher: list[tuple[str, float, float]]


@dataclass
class ClaimCheck:
    title: str
    source: str
    best: str
    alpha: float
    problems: dict[str, ClaimOnProblem]


@dataclass
class SectionReport:
    section: SectionSpec
    groups: list[GroupReport]
    runs_per_cell: int
    #: CPU time of the section's runs (a sweep's base cell, a row of every group, counted once)
    cpu_s: float
    show_feasible: bool
    show_unspent: bool
    feasible_notes: list[str]
    average_ranks: dict[str, float]
    pairs_across: list[PairComparison]
    friedman: FriedmanResult | None
    reference: ReferenceComparison | None
    claim: ClaimCheck | None
    #: the section's full number of runs per cell (its ``runs``); fewer were run in a quick report
    full_runs: int = 0

    @property
    def quick(self) -> bool:
        return self.runs_per_cell < self.full_runs

    @property
    def compares(self) -> bool:
        """Whether any group has two or more rows to compare."""
        return any(len(g.rows) > 1 for g in self.groups)

    @property
    def can_name_winners(self) -> bool:
        """Whether any group's tests can reach significance at these numbers of runs."""
        return any(g.smallest_p < self.section.reports.alpha for g in self.groups)


@dataclass
class ExperimentReport:
    name: str
    title: str
    description: str
    #: how the report was made: the command, runs executed and reused, executor, wall time
    invocation: dict[str, Any]
    sections: list[SectionReport]

    @property
    def quick(self) -> bool:
        """A quick report: some section ran fewer runs per cell than its full number."""
        return any(s.quick for s in self.sections)

    @property
    def mode(self) -> str:
        return "quick" if self.quick else "full"

    @property
    def show_summary(self) -> bool:
        return len(self.sections) > 1 or any(s.section.reference is not None for s in self.sections)
