"""docs/flight.md's table of `metaswarm reproduce flight --full` is the report's summary stored
under docs/flight-results/ (summary.json, written by that command): every row follows from the
stored pairs and rows, the summary is of the full mode with every cell's full number of runs, and
its sections and cells are those of the bundled flight experiment."""

import json
from pathlib import Path

from metaswarm.experiments import load_experiment
from metaswarm.registry import get_registry
from tests.ucav.page_tables import shown_p, table_rows

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "flight.md"
SUMMARY = ROOT / "docs" / "flight-results" / "summary.json"
HEADER = ("| plans searched with | case | algorithm | open: mean (median) | closed: mean (median) "
          "| open − closed, medians | rank-sum p | Holm-corrected p | verdict | feasible flights, open / closed |")
#: the part of the bundled experiment -> how the page names its method
PARTS = {"flight-penalty": "the paper's penalty", "flight-feasibility": "the feasibility rules"}


def number(value: float) -> str:
    return f"{value:.2f}"


def expected_rows(summary: dict) -> list[str]:
    """The page's rows, in the report's order: for each part, each case and each open/closed pair."""
    rows = []
    for section in summary["sections"]:
        for group in section["groups"]:
            by_label = {r["algorithm"]: r for r in group["rows"]}
            for pair in group["pairs"]:
                a, b = by_label[pair["a"]], by_label[pair["b"]]
                algorithm = pair["a"].removesuffix(" open")
                assert pair["b"] == f"{algorithm} closed"
                feasible = f"{round(a['feasible_share'] * a['n'])}/{a['n']} / {round(b['feasible_share'] * b['n'])}/{b['n']}"
                rows.append(
                    f"| {PARTS[section['name']]} | {group['name']} | {algorithm} "
                    f"| {number(a['mean'])} ({number(a['median'])}) | {number(b['mean'])} ({number(b['median'])}) "
                    f"| {number(a['median'] - b['median'])} | {shown_p(pair['p'])} | {shown_p(pair['p_holm'])} "
                    f"| {pair['verdict']} | {feasible} |"
                )
    return rows


def test_the_page_table_is_the_stored_full_summary():
    summary = json.loads(SUMMARY.read_text())
    assert table_rows(PAGE, HEADER) == expected_rows(summary)


def test_the_stored_summary_is_the_full_run_of_the_bundled_experiment():
    summary = json.loads(SUMMARY.read_text())
    experiment = load_experiment(get_registry().experiment("flight").path)
    assert summary["mode"] == "full"
    assert summary["invocation"]["command"].startswith("metaswarm reproduce flight --full")
    assert [s["name"] for s in summary["sections"]] == [s.name for s in experiment.sections] == list(PARTS)
    for stored, section in zip(summary["sections"], experiment.sections):
        cells = {(c.problem.label, c.algorithm.label) for c in section.cells()}
        rows = {(r["problem"], r["algorithm"]): r for g in stored["groups"] for r in g["rows"]}
        assert set(rows) == cells
        assert all(r["n"] == section.runs and r["n_invalid"] == 0 for r in rows.values())
