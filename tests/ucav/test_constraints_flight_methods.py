"""docs/constraints.md's table of closed-loop flights under each constraint-handling method is the
summary that `metaswarm experiment .../constraints/flight-methods.toml` wrote, stored as
docs/constraints-results/flight-methods.json: every row follows from the stored rows and pairs,
and the summary holds every cell of the experiment file with its full number of runs."""

import json
from pathlib import Path

from metaswarm.experiments import load_experiment
from tests.ucav.page_tables import shown_p, table_rows

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "constraints.md"
SUMMARY = ROOT / "docs" / "constraints-results" / "flight-methods.json"
SPEC = ROOT / "problems" / "metaswarm_ucav" / "experiments" / "constraints" / "flight-methods.toml"
HEADER = ("| case | plans searched with | time inside zones: mean (median) | feasible flights "
          "| against penalty: rank-sum p | Holm-corrected p | verdict |")
BASELINE = "PPPIO penalty"


def expected_rows(summary: dict) -> list[str]:
    rows = []
    (section,) = summary["sections"]
    for group in section["groups"]:
        pairs = {p["b"]: p for p in group["pairs"] if p["a"] == BASELINE}
        for row in group["rows"]:
            pair = pairs.get(row["algorithm"])
            k = round(row["feasible_share"] * row["n"])
            rows.append(
                f"| {group['name']} | {row['algorithm'].removeprefix('PPPIO ')} "
                f"| {row['mean']:.2f} ({row['median']:.2f}) | {k}/{row['n']} "
                f"| {shown_p(pair['p']) if pair else ''} | {shown_p(pair['p_holm']) if pair else ''} "
                f"| {pair['verdict'] if pair else 'baseline'} |"
            )
    return rows


def test_the_page_table_is_the_stored_summary():
    assert table_rows(PAGE, HEADER) == expected_rows(json.loads(SUMMARY.read_text()))


def test_the_stored_summary_holds_every_cell_of_the_experiment_file_at_its_full_runs():
    summary = json.loads(SUMMARY.read_text())
    (section,) = load_experiment(SPEC).sections
    assert summary["mode"] == "full"
    cells = {(c.problem.label, c.algorithm.label) for c in section.cells()}
    rows = {(r["problem"], r["algorithm"]): r for g in summary["sections"][0]["groups"] for r in g["rows"]}
    assert set(rows) == cells and len(cells) == 12
    assert all(r["n"] == section.runs == 20 and r["n_invalid"] == 0 for r in rows.values())
