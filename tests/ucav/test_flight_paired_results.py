"""docs/flight.md's case 2 rows of the paired open/closed-loop table are what
``python -m metaswarm_ucav.flight.paired`` printed, stored under docs/flight-results/ (one JSON
line per seed, then the summary line): every figure of a row follows from the per-seed lines, and
the stored summary, the signed-rank p-value included, follows from them too."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "flight.md"
RESULTS = ROOT / "docs" / "flight-results"
STORED = {("case 2", "PPPIO"): "paired-case2-pppio.jsonl", ("case 2", "DE"): "paired-case2-de.jsonl"}


def read_stored(name: str) -> tuple[list[dict], dict]:
    lines = [json.loads(line) for line in (RESULTS / name).read_text().splitlines() if line.strip()]
    return lines[:-1], lines[-1]


def table_row(case: str, algorithm: str, seeds: list[dict]) -> str:
    """The page's row for these per-seed records (the columns of the table in docs/flight.md)."""
    open_t = np.array([s["open"]["time_inside"] for s in seeds])
    closed_t = np.array([s["closed"]["time_inside"] for s in seeds])
    n = len(seeds)
    p = stats.wilcoxon(open_t, closed_t, zero_method="wilcox").pvalue
    under_open = sum(s["open"]["under_length"] > 0 for s in seeds)
    under_closed = sum(s["closed"]["under_length"] > 0 for s in seeds)
    flown = sum(s["closed"]["replans"] for s in seeds)
    not_flown = sum(s["closed"]["rejected"] for s in seeds)

    def mm(x):
        return f"{np.mean(x):.1f} ({np.median(x):.1f})"

    return (f"| {case} | {algorithm} | {n} | {mm(open_t)} | {mm(closed_t)} | {mm(open_t - closed_t)} | "
            f"{int((closed_t < open_t).sum())} of {n} | {p:.4f} | {under_open}/{n} / {under_closed}/{n} | "
            f"{flown} / {not_flown} |")


@pytest.mark.parametrize("case, algorithm", sorted(STORED))
def test_the_page_row_follows_from_the_stored_flights(case, algorithm):
    seeds, summary = read_stored(STORED[(case, algorithm)])
    assert [s["seed"] for s in seeds] == list(range(20))
    assert {s["case"] for s in seeds} == {int(case.split()[1])} and {s["algorithm"] for s in seeds} == {algorithm.lower()}
    assert table_row(case, algorithm, seeds) in PAGE.read_text().splitlines()


@pytest.mark.parametrize("name", sorted(STORED.values()))
def test_the_stored_summary_follows_from_its_seeds(name):
    seeds, summary = read_stored(name)
    open_t = np.array([s["open"]["time_inside"] for s in seeds])
    closed_t = np.array([s["closed"]["time_inside"] for s in seeds])
    assert summary["pairs"] == len(seeds)
    assert summary["open_mean"] == pytest.approx(open_t.mean()) and summary["closed_mean"] == pytest.approx(closed_t.mean())
    assert summary["margin_median"] == pytest.approx(np.median(open_t - closed_t))
    assert summary["closed_lower"] == int((closed_t < open_t).sum()) and summary["equal"] == int((closed_t == open_t).sum())
    assert summary["signed_rank_p"] == pytest.approx(stats.wilcoxon(open_t, closed_t, zero_method="wilcox").pvalue)
