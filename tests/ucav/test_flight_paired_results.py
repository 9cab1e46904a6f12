"""docs/flight.md's paired open/closed-loop table is what ``python -m metaswarm_ucav.flight.paired``
printed, stored under docs/flight-results/ (one JSON line per seed, then the summary line): every
figure of every row (cases 1, 2 and 3, PPPIO and DE, seeds 0 to 19) follows from the per-seed
lines, the Holm correction over the six signed-rank p-values and the count of flights under the
terrain follow from all six files, and the page's finding is the one these figures give. The
stored summary, the signed-rank p-value included, follows from the per-seed lines too."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from metaswarm.experiments.stats import holm
from tests.ucav.page_tables import shown_p

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "flight.md"
RESULTS = ROOT / "docs" / "flight-results"
ROWS = [(f"case {case}", algorithm) for case in (1, 2, 3) for algorithm in ("PPPIO", "DE")]
STORED = {(case, algorithm): f"paired-{case.replace(' ', '')}-{algorithm.lower()}.jsonl" for case, algorithm in ROWS}
SIGNIFICANCE = 0.05


def read_stored(name: str) -> tuple[list[dict], dict]:
    lines = [json.loads(line) for line in (RESULTS / name).read_text().splitlines() if line.strip()]
    return lines[:-1], lines[-1]


def inside_times(seeds: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    return (np.array([s["open"]["time_inside"] for s in seeds]),
            np.array([s["closed"]["time_inside"] for s in seeds]))


def signed_rank_p(seeds: list[dict]) -> float:
    open_t, closed_t = inside_times(seeds)
    return float(stats.wilcoxon(open_t, closed_t, zero_method="wilcox").pvalue)


def holm_by_row() -> dict[tuple[str, str], float]:
    """Holm–Bonferroni over the six (case, algorithm) signed-rank p-values of the table."""
    raw = [signed_rank_p(read_stored(STORED[row])[0]) for row in ROWS]
    return dict(zip(ROWS, holm(raw)))


def table_row(case: str, algorithm: str, seeds: list[dict], p_holm: float) -> str:
    """The page's row for these per-seed records (the columns of the table in docs/flight.md)."""
    open_t, closed_t = inside_times(seeds)
    n = len(seeds)
    under_open = sum(s["open"]["under_length"] > 0 for s in seeds)
    under_closed = sum(s["closed"]["under_length"] > 0 for s in seeds)
    flown = sum(s["closed"]["replans"] for s in seeds)
    not_flown = sum(s["closed"]["rejected"] for s in seeds)

    def mm(x):
        return f"{np.mean(x):.1f} ({np.median(x):.1f})"

    return (f"| {case} | {algorithm} | {n} | {mm(open_t)} | {mm(closed_t)} | {mm(open_t - closed_t)} | "
            f"{int((closed_t < open_t).sum())} of {n} | {shown_p(signed_rank_p(seeds))} | {shown_p(p_holm)} | "
            f"{under_open}/{n} / {under_closed}/{n} | {flown} / {not_flown} |")


def terrain_line() -> str:
    """The page's count of flights whose certified flown track went under the terrain."""
    seeds = [s for row in ROWS for s in read_stored(STORED[row])[0]]
    under = {loop: sum(s[loop]["under_length"] > 0 for s in seeds) for loop in ("closed", "open")}
    return (f"- **Under the terrain: {under['closed']} of {len(seeds)} closed-loop flights** (certified flown "
            f"track, `under_length > 0`), and {under['open']} of {len(seeds)} open-loop flights.")


def pairs_line() -> str:
    """The page's count of the pairs where the closed loop was lower, equal and higher."""
    times = [inside_times(read_stored(STORED[row])[0]) for row in ROWS]
    open_t, closed_t = np.concatenate([o for o, c in times]), np.concatenate([c for o, c in times])
    return (f"- **Not on every seed**: of the {open_t.size} pairs the closed loop was lower in "
            f"{int((closed_t < open_t).sum())}, equal in {int((closed_t == open_t).sum())} "
            f"({int(((closed_t == 0) & (open_t == 0)).sum())} of them 0 both ways) and higher in "
            f"{int((closed_t > open_t).sum())}:")


def replans_line() -> str:
    """The page's count of the closed loops' replans that were not flown (adoption, spec C9)."""
    seeds = [s for row in ROWS for s in read_stored(STORED[row])[0]]
    flown, not_flown = sum(s["closed"]["replans"] for s in seeds), sum(s["closed"]["rejected"] for s in seeds)
    return (f"- **Replans not flown: {not_flown} of {flown + not_flown}**: the rest of the current route was "
            f"judged at least as good under the feasibility rules.")


def finding_line() -> str:
    """The page's verdict: closed loop lower on every row after Holm, or the rows where it is not."""
    failing = []
    for row, p in holm_by_row().items():
        open_t, closed_t = inside_times(read_stored(STORED[row])[0])
        if not (p < SIGNIFICANCE and (open_t - closed_t).mean() > 0):
            failing.append(f"{row[0]} {row[1]} (Holm-corrected p {shown_p(p)})")
    if not failing:
        largest = max(holm_by_row().values())
        return (f"- **The closed loop spent less time inside zones than the open loop on every case and algorithm "
                f"after Holm** (largest Holm-corrected p {shown_p(largest)}, below {SIGNIFICANCE}).")
    return ("- **The closed loop is not lower on every case after Holm**: not significantly lower (Holm-corrected "
            f"p below {SIGNIFICANCE}) on " + ", ".join(failing) + ".")


@pytest.mark.parametrize("case, algorithm", ROWS)
def test_the_page_row_follows_from_the_stored_flights(case, algorithm):
    seeds, summary = read_stored(STORED[(case, algorithm)])
    assert [s["seed"] for s in seeds] == list(range(20))
    assert {s["case"] for s in seeds} == {int(case.split()[1])} and {s["algorithm"] for s in seeds} == {algorithm.lower()}
    assert table_row(case, algorithm, seeds, holm_by_row()[(case, algorithm)]) in PAGE.read_text().splitlines()


def test_the_table_has_exactly_the_six_stored_rows():
    rows = [line for line in PAGE.read_text().splitlines() if re.match(r"\| case \d+ \|", line)]
    assert rows == [table_row(case, algorithm, read_stored(STORED[(case, algorithm)])[0], holm_by_row()[(case, algorithm)])
                    for case, algorithm in ROWS]


def test_the_holm_correction_is_the_step_down_over_the_six_rows():
    raw = {row: signed_rank_p(read_stored(STORED[row])[0]) for row in ROWS}
    ordered = sorted(ROWS, key=raw.get)
    running = 0.0
    for rank, row in enumerate(ordered):
        running = max(running, min(1.0, (len(ROWS) - rank) * raw[row]))
        assert holm_by_row()[row] == pytest.approx(running)


def test_the_page_counts_the_flights_under_the_terrain():
    assert terrain_line() in PAGE.read_text().splitlines()


def test_the_page_counts_the_pairs_lower_equal_and_higher():
    assert pairs_line() in PAGE.read_text().splitlines()


def test_the_page_counts_the_replans_not_flown():
    assert replans_line() in PAGE.read_text().splitlines()


def test_the_page_states_the_finding_the_figures_give():
    assert finding_line() in PAGE.read_text().splitlines()


@pytest.mark.parametrize("name", sorted(STORED.values()))
def test_the_stored_summary_follows_from_its_seeds(name):
    seeds, summary = read_stored(name)
    open_t, closed_t = inside_times(seeds)
    assert summary["pairs"] == len(seeds)
    assert summary["open_mean"] == pytest.approx(open_t.mean()) and summary["closed_mean"] == pytest.approx(closed_t.mean())
    assert summary["margin_median"] == pytest.approx(np.median(open_t - closed_t))
    assert summary["closed_lower"] == int((closed_t < open_t).sum()) and summary["equal"] == int((closed_t == open_t).sum())
    assert summary["signed_rank_p"] == pytest.approx(stats.wilcoxon(open_t, closed_t, zero_method="wilcox").pvalue)
