"""The report's one verdict per table: a quick or a full report says so at its top, a winner is
named only when a Holm-corrected test finds it better than every other row, rows are ranked by
feasible share and median (never by a mean), and parts that run the same cells say whether
their verdicts agree."""

import json
import math
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.experiments import load_experiment, run_experiment
from metaswarm.experiments.report import GroupReport, RowStats, _group_markdown
from metaswarm.experiments.report.verdicts import compare_leader, standing, standing_ranks
from metaswarm.experiments.stats import rank_sum, smallest_rank_sum_p, summarize, wilson_interval

#: random search against DE on a 2-D sphere: after 300 evaluations DE's costs lie orders of
#: magnitude below every one of random search's, so 6 runs each tell them apart
CLEAR = """
title = "clear"
runs = 6
quick_runs = 2
[termination]
evaluations = 300
[reports]
convergence = false
[[problems]]
name = "sphere"
label = "sphere"
dim = 2
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 10
[[algorithms]]
name = "de"
label = "DE"
population_size = 10
"""


def run_report(tmp_path, text: str, name: str = "exp", **kwargs) -> tuple[str, dict]:
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(text))
    out = tmp_path / f"out-{name}"
    report = run_experiment(load_experiment(path), out, workers=1, progress=False, **kwargs).read_text()
    return report, json.loads((out / "summary.json").read_text())


def row(label: str, costs, feasible: list[bool] | None = None) -> RowStats:
    c = [float(x) for x in costs]
    k = None if feasible is None else sum(feasible)
    return RowStats(label, "p", label, c, summarize(c), 0, 0, 0, 0, 0, 0,
                    feasible_share=None if feasible is None else k / len(feasible), feasible_runs=k,
                    feasible_ci=None if feasible is None else wilson_interval(k, len(feasible)), best_x=None, best_seed=None, best_record=None)


def test_a_quick_report_says_so_and_names_no_winner(tmp_path):
    text, data = run_report(tmp_path, CLEAR, quick=True)
    top = text.split("## ", 1)[0] if "## " in text else text.split("#### ", 1)[0]
    assert "**Quick report**: fewer runs per cell than the full report (clear: 2 of 6)." in top
    assert "With 2 runs per cell no test can reach significance at 0.05: no winner is named anywhere." in top
    assert "is best**" not in text and "**DE**" not in text and "**RS**" not in text
    assert "**Verdict: no winner is named.** At these numbers of runs no test can reach significance" in text
    assert data["mode"] == "quick"
    (section,) = data["sections"]
    assert (section["quick"], section["can_name_winners"], section["runs_per_cell"], section["full_runs_per_cell"]) == (
        True, False, 2, 6)
    (group,) = section["groups"]
    assert group["winner"] is None and group["best"] == "DE"  # DE leads by median, but is not named
    assert group["smallest_possible_p_holm"] == pytest.approx(1 / 3)
    assert not any(r["winner"] for r in group["rows"])


def test_a_full_report_with_a_clear_difference_names_the_winner(tmp_path):
    text, data = run_report(tmp_path, CLEAR)
    assert text.startswith("# clear\n\n**Full report**: every section ran its full number of runs per cell (clear: 6).")
    assert "**Quick report**" not in text
    assert "**Verdict: DE is best** (first by median final cost, and significantly better than every other row" in text
    assert "| **DE** | 6 |" in text and "| RS | 6 |" in text
    (section,) = data["sections"]
    (group,) = section["groups"]
    assert data["mode"] == "full" and group["winner"] == "DE" and section["can_name_winners"]
    (test,) = group["leader_tests"]
    assert test["row"] == "RS" and test["beats"] and not test["loses"] and test["p_holm"] < 0.05
    assert [r["winner"] for r in group["rows"]] == [False, True]


def test_one_infeasible_run_with_a_huge_cost_does_not_decide_the_ranking(tmp_path):
    # A's mean is ruled by one run with a penalty cost; its median and its ranks are not
    a = row("A", [1.0, 1.1, 1.2, 1.3, 1.4, 1e12], feasible=[True] * 5 + [False])
    b = row("B", [2.0, 2.1, 2.2, 2.3, 2.4, 2.5], feasible=[True] * 5 + [False])
    assert a.stats["mean"] > b.stats["mean"]
    assert standing(a) < standing(b) and standing_ranks([a, b]) == {"A": 1.0, "B": 2.0}
    tests, smallest = compare_leader([a, b], "A", 0.05)
    assert smallest < 0.05 and not tests[0].beats  # A's huge run ranks above all of B's: no clear winner
    group = GroupReport("p", "p", [b, a], "A", alpha=0.05, leader_tests=tests, smallest_p=smallest)
    (tmp_path / "exp.toml").write_text(textwrap.dedent(CLEAR))
    section = load_experiment(tmp_path / "exp.toml").sections[0]
    md = "\n".join(_group_markdown(section, group, True, False))
    assert "A is first by feasible share, then median final cost but does not differ significantly" in md
    # a feasible share that is higher comes first, whatever the costs
    c = row("C", [5.0] * 6, feasible=[True] * 6)
    assert standing_ranks([a, b, c]) == {"C": 1.0, "A": 2.0, "B": 3.0}


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 12), st.integers(2, 12))
def test_no_pair_of_samples_reaches_below_the_smallest_rank_sum_p(n_a, n_b):
    floor = smallest_rank_sum_p(n_a, n_b)
    apart = rank_sum(list(range(n_a)), list(range(100, 100 + n_b)))  # every run of one below the other's
    assert apart == pytest.approx(floor)
    mixed = rank_sum([0.0] + list(range(100, 99 + n_a)), list(range(50, 50 + n_b)))
    assert mixed >= floor - 1e-12


def test_too_few_runs_have_no_smallest_p():
    assert math.isnan(smallest_rank_sum_p(1, 5))


def test_parts_that_run_the_same_cells_say_whether_their_verdicts_agree(tmp_path):
    (tmp_path / "six.toml").write_text(textwrap.dedent(CLEAR).replace('title = "clear"', 'name = "six"\ntitle = "six runs"'))
    (tmp_path / "two.toml").write_text(textwrap.dedent(CLEAR).replace('title = "clear"', 'name = "two"\ntitle = "two runs"')
                                       .replace("runs = 6", "runs = 2"))
    suite = """
    name = "suite"
    title = "two parts, the same cells"
    seed = 5
    parts = ["six.toml", "two.toml"]
    """
    text, data = run_report(tmp_path, suite, name="suite")
    six, two = data["sections"]
    assert six["groups"][0]["winner"] == "DE" and two["groups"][0]["winner"] is None
    (shared,) = six["groups"][0]["shared_cells"]
    assert shared["section"] == "two runs" and shared["rows"] == {"RS": "RS", "DE": "DE"}
    assert (shared["runs_here"], shared["runs_there"], shared["runs_in_common"]) == (6, 2, 2)
    assert ("The cells RS, DE are also in two runs, sphere, with 2 runs per cell (2 of them the same runs as here). "
            "Its verdict (no winner) differs from this one (DE) because the two rest on different data: "
            "2 runs per cell there against 6 here.") in text
    assert ("The cells RS, DE are also in six runs, sphere, with 6 runs per cell (2 of them the same runs as here). "
            "Its verdict (DE) differs from this one (no winner)") in text
    assert data["invocation"]["shared"] == 2 * 2  # the two-run part's runs are the six-run part's first two


def test_a_quick_report_of_one_row_per_table_does_not_talk_of_significance(tmp_path):
    one = CLEAR.split("[[algorithms]]")[0] + "[[algorithms]]" + CLEAR.split("[[algorithms]]")[1]
    text, data = run_report(tmp_path, one, quick=True)
    assert "**Quick report**: fewer runs per cell than the full report (clear: 2 of 6)." in text
    assert "no test can reach significance" not in text and "Verdict" not in text
    assert data["sections"][0]["groups"][0]["winner"] is None
