"""docs/constraints.md's measured feasible shares: the page's table is the stored summaries under
docs/constraints-results/ that the page's two commands wrote (one per method), every share's
Wilson interval follows from its counts, and the experiment files behind them run the very cells
(the same seeds) of `metaswarm reproduce constraints --full`."""

import csv
import re
from pathlib import Path

import pytest

from metaswarm.experiments import load_experiment, plan
from metaswarm.experiments.stats import wilson_interval

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "constraints.md"
RESULTS = ROOT / "docs" / "constraints-results"
STUDY = ROOT / "problems" / "metaswarm_ucav" / "experiments" / "constraints"
#: the subset experiment files and the one method each runs
SPECS = {"feasible-share.toml": "feasibility", "feasible-share-epsilon.toml": "epsilon"}
#: experiment file measured on the page -> the summary.csv its page command wrote, stored under RESULTS
STUDIES = {"feasible-share.toml": "feasibility.csv", "feasible-share-epsilon.toml": "epsilon.csv"}
HEADER = "| case | algorithm | runs | feasible runs | feasible share (%) | Wilson 95 % interval (%) | median final cost |"
COMMAND = re.compile(r"\$ metaswarm experiment problems/metaswarm_ucav/experiments/constraints/(feasible-share\S*\.toml) "
                     r"--runs (\d+) --workers \d --out \S+")


def page_table() -> dict[tuple[str, str], list[str]]:
    """The rows of the page's feasible-share table, by (problem label, algorithm label)."""
    lines = PAGE.read_text().splitlines()
    start = lines.index(HEADER) + 2  # the header and its alignment row
    rows = {}
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[(cells[0], cells[1])] = cells[2:]
    return rows


def stored_summary(spec: str) -> dict[tuple[str, str], dict[str, str]]:
    with (RESULTS / STUDIES[spec]).open(newline="") as handle:
        return {(r["problem"], r["algorithm"]): r for r in csv.DictReader(handle)}


def page_runs() -> dict[str, int]:
    """Runs per cell of each experiment file, from the page's commands."""
    return {spec: int(runs) for spec, runs in COMMAND.findall(PAGE.read_text())}


def test_the_page_table_is_the_stored_summaries_and_its_intervals_follow_from_the_counts():
    table = page_table()
    commands = page_runs()
    assert set(commands) == set(STUDIES)
    expected = {key: (commands[spec], row) for spec in STUDIES for key, row in stored_summary(spec).items()}
    assert set(table) == set(expected) and len(table) == 12 * len(STUDIES)
    for key, (n, feasible, share, interval, median) in table.items():
        runs, row = expected[key]
        k = round(float(row["feasible_share"]) * int(row["n"]))
        assert int(n) == int(row["n"]) == runs and int(row["n_invalid"]) == 0, key
        assert feasible == f"{k}/{runs}", key
        assert share == f"{100 * k / runs:.1f}", key
        low, high = wilson_interval(k, runs)
        assert abs(low - float(row["feasible_ci_low"])) < 1e-12 and abs(high - float(row["feasible_ci_high"])) < 1e-12
        assert interval == f"{100 * low:.1f}–{100 * high:.1f}", key
        assert median == f"{float(row['median']):.4f}", key
        assert float(row["feasible_recheck_share"]) == float(row["feasible_share"]), key  # the page says they agree


@pytest.mark.parametrize("spec", sorted(STUDIES))
def test_each_summary_holds_the_cells_of_its_experiment_file_and_nothing_else(spec):
    (section,) = load_experiment(STUDY / spec).sections
    cells = {(c.problem.label, c.algorithm.label) for c in section.cells()}
    summary = stored_summary(spec)
    assert set(summary) == cells
    assert {r["section"] for r in summary.values()} == {section.name}
    assert {a.constraint_handling for a in section.algorithms} == {SPECS[spec]}
    assert {label.split()[0] for _, label in cells} == {"PPPIO", "PSO", "DE", "JADE"}


@pytest.mark.parametrize("spec", sorted(SPECS))
def test_the_subset_runs_the_first_runs_of_the_full_study_with_the_same_seeds_and_settings(spec, registry):
    from metaswarm.experiments.runner import validate_buildable

    subset = load_experiment(STUDY / spec)
    validate_buildable(subset, registry)
    full = {(t.problem_label, t.algorithm_label, t.run): (t.seed, t.key)
            for t in plan(load_experiment(STUDY / "constraints.toml"), runs=3)}
    tasks = plan(subset, runs=3)
    assert len(tasks) == 12 * 3
    (section,) = subset.sections
    assert {a.constraint_handling for a in section.algorithms} == {SPECS[spec]}
    for t in tasks:
        assert full[(t.problem_label, t.algorithm_label, t.run)] == (t.seed, t.key), (t.problem_label, t.algorithm_label)
    assert len(plan(subset)) == 12 * 100 and len(plan(subset, quick=True)) == 12 * 2
