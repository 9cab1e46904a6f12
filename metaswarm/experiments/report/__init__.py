"""The report of an experiment: ``REPORT.md``, ``summary.csv``, ``summary.json``, figures (PNG).

Computed once, rendered many times: :mod:`.compute` reads the records (one cell at a time)
into the model of :mod:`.model` (per section its groups, per group its rows with their
statistics, tests and effect sizes; average ranks, the Friedman test, pairs, the comparisons
with a ``[reference]`` and a ``[claim]`` of :mod:`.comparisons`); :mod:`.figures` draws the
figures from it; :mod:`.markdown` renders it as ``REPORT.md`` and :mod:`.export` as
``summary.json`` and ``summary.csv``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from metaswarm.base.io import write_text_atomic
from metaswarm.experiments.spec import ExperimentSpec, SectionSpec
from metaswarm.experiments.store import Store, Task
from metaswarm.experiments.report.comparisons import check_claim, compare_reference, order_labels, ordering_agreement
from metaswarm.experiments.report.compute import compute_group, compute_report, compute_section, test_against
from metaswarm.experiments.report.export import TIMING_FIELDS, claim_json, ordering_facts, render_csv, render_json, summary_data
from metaswarm.experiments.report.figures import IMAGE_SUFFIXES
# the formatting helpers stay importable from here, as before the split
from metaswarm.experiments.report.markdown import _fmt, _fmt_p, _group_markdown, _p_is, claim_lines, ordering_lines, render_markdown  # noqa: F401
from metaswarm.experiments.report.model import (ClaimCheck, ExperimentReport, FriedmanResult, GroupReport, OrderingComparison, PairComparison,
                    ReferenceComparison, RowStats, SectionReport)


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
    report = compute_report(experiment, tasks, out, registry=registry, invocation=invocation, workers=workers,
                            warn=warn, progress=progress)
    write_text_atomic(out / "summary.json", render_json(report))
    write_text_atomic(out / "summary.csv", render_csv(report))
    path = out / "REPORT.md"
    write_text_atomic(path, render_markdown(report))
    return path


def compare_orderings(reference: dict[str, float], ours: dict[str, float], costs: dict[str, list[float]],
                      alpha: float, ref_name: str = "the paper",
                      tested: dict[frozenset, float] | None = None) -> tuple[list[str], dict[str, Any]]:
    """Plain-words comparison of two orderings (lower is better) over their common labels, and
    its facts: :func:`.comparisons.order_labels` rendered by :func:`.markdown.ordering_lines`."""
    comparison = order_labels(reference, ours, costs, alpha, ref_name=ref_name, tested=tested)
    return ordering_lines(comparison), ordering_facts(comparison)


def claim_markdown(section: SectionSpec, groups: list[GroupReport]) -> tuple[list[str], dict[str, Any]]:
    """A ``[claim]`` checked against the groups, in plain words and as data."""
    claim = check_claim(section, groups)
    return claim_lines(claim), claim_json(claim)


__all__ = [
    "ClaimCheck", "ExperimentReport", "FriedmanResult", "GroupReport", "IMAGE_SUFFIXES", "OrderingComparison",
    "PairComparison", "ReferenceComparison", "RowStats", "SectionReport", "TIMING_FIELDS", "check_claim",
    "claim_markdown", "compare_orderings", "compare_reference", "compute_group", "compute_report", "compute_section",
    "ordering_agreement", "render_csv", "render_json", "render_markdown", "summary_data", "test_against",
    "write_report",
]
