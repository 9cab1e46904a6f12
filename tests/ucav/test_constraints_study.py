"""docs/constraints.md's table of the constraint-handling study is the stored summary of the
cells of `metaswarm reproduce constraints --full` (docs/constraints-results/study.csv): every
row follows from its stored row, every Wilson interval from its counts, and every stored row is a
cell of the study's experiment files, run with the study's seeds, at the runs the page states,
which are all the runs of `--full`."""

import csv
import re
from pathlib import Path

import pytest

from metaswarm.experiments import load_experiment, plan
from metaswarm.experiments.stats import wilson_interval
from tests.ucav.page_tables import shown_p, table_rows

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "constraints.md"
RESULTS = ROOT / "docs" / "constraints-results"
STUDY = ROOT / "problems" / "metaswarm_ucav" / "experiments" / "constraints" / "constraints.toml"
CASES = ("case 1", "case 2", "case 3")
FIVE = ("pppio", "pio", "pso", "de", "jade")
#: stored summary -> (the sections, the problems) whose cells it holds
PROBLEMS = CASES + ("SPSO terrain",)
SUMMARIES = {"study.csv": (FIVE + ("cmaes",), PROBLEMS)}
HEADER = ("| problem | algorithm | method | feasible runs | Wilson 95 % interval (%) | median cost F "
          "| Vargha–Delaney effect against penalty | rank-sum p, Holm | Fisher p, Holm | verdict |")
ALGORITHMS = ("PPPIO", "PIO", "PSO", "DE", "JADE", "CMA-ES")
METHODS = ("penalty", "feasibility", "epsilon", "stochastic_ranking")
#: "<runs> runs per cell" of a stored summary, as the page states it
RUNS = re.compile(r"`(study[a-z-]*\.csv)`: (\d+) runs per cell")


def stored_rows() -> list[dict[str, str]]:
    rows = []
    for name in SUMMARIES:
        with (RESULTS / name).open(newline="") as handle:
            rows += [dict(r, stored=name) for r in csv.DictReader(handle)]
    return rows


def split(label: str) -> tuple[str, str]:
    algorithm, method = label.rsplit(" ", 1)
    return algorithm, method


def order(row: dict[str, str]) -> tuple:
    algorithm, method = split(row["algorithm"])
    return PROBLEMS.index(row["problem"]), ALGORITHMS.index(algorithm), METHODS.index(method)


def expected_line(r: dict[str, str]) -> str:
    algorithm, method = split(r["algorithm"])
    n = int(r["n"])
    k = round(float(r["feasible_share"]) * n)
    low, high = wilson_interval(k, n)
    base = method == "penalty"
    cells = [r["problem"], algorithm, method.replace("_", " "), f"{k}/{n}", f"{100 * low:.1f}–{100 * high:.1f}",
             f"{float(r['median']):.4f}",
             "" if base else f"{float(r['vd_a12']):.2f}",
             "" if base else shown_p(float(r["p_holm"])),
             "" if base else shown_p(float(r["p_feasible_holm"])),
             r["verdict"]]
    return "| " + " | ".join(cells) + " |"


def test_the_page_table_is_the_stored_summaries():
    rows = sorted(stored_rows(), key=order)
    assert table_rows(PAGE, HEADER) == [expected_line(r) for r in rows]


def test_each_stored_interval_and_share_follows_from_its_counts():
    for r in stored_rows():
        n = int(r["n"])
        k = round(float(r["feasible_share"]) * n)
        assert abs(k - float(r["feasible_share"]) * n) < 1e-9 and int(r["n_invalid"]) == 0
        low, high = wilson_interval(k, n)
        assert abs(low - float(r["feasible_ci_low"])) < 1e-12 and abs(high - float(r["feasible_ci_high"])) < 1e-12
        algorithm, method = split(r["algorithm"])
        assert r["baseline"] == f"{algorithm} penalty"
        assert (r["verdict"] == "baseline") == (method == "penalty")


@pytest.mark.parametrize("name", sorted(SUMMARIES))
def test_each_summary_holds_every_cell_of_its_problems_in_the_study_at_the_runs_the_page_states(name):
    study = load_experiment(STUDY)
    sections, problems = SUMMARIES[name]
    cells = {(s.name, c.problem.label, c.algorithm.label) for s in study.sections for c in s.cells()
             if s.name in sections and c.problem.label in problems}
    with (RESULTS / name).open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert {(r["section"], r["problem"], r["algorithm"]) for r in rows} == cells
    assert len(cells) == len(sections) * len(METHODS) * len(problems)
    stated = dict(RUNS.findall(PAGE.read_text()))
    assert {int(r["n"]) for r in rows} == {int(stated[name])}
    assert int(stated[name]) == min(s.runs for s in study.sections if s.name in sections)   # every run of --full
    assert all(s.reports.measure == "total" for s in study.sections)  # the page's "cost F"


def test_the_study_draws_the_seeds_the_stored_summaries_name():
    """A stored best run's seed is the seed the study gives that cell's run (run i: the same seed
    and run spec in every file that holds the cell, so a stored summary's numbers are the study's)."""
    tasks = {(t.section, t.problem_label, t.algorithm_label): set() for t in plan(load_experiment(STUDY))}
    for t in plan(load_experiment(STUDY)):
        tasks[(t.section, t.problem_label, t.algorithm_label)].add(t.seed)
    for r in stored_rows():
        assert int(r["best_run_seed"]) in tasks[(r["section"], r["problem"], r["algorithm"])]
