"""Statistics and report contents: Holm, rank-sum, ranks, orderings in words, sweeps, UCAV paths."""

import json
import math
import textwrap

import numpy as np
import pytest
from scipy.stats import mannwhitneyu

from metaswarm.experiments import load_experiment, plan, run_experiment
from metaswarm.experiments.critical_difference import cliques
from metaswarm.tools.progress import ProgressReport
from metaswarm.experiments.report import compare_orderings
from metaswarm.experiments.stats import (
    vd_a12, average_ranks, effect_words, fisher_share, friedman, holm, rank_sum, ranks, summarize, wilson_interval,
)


def test_holm_matches_the_step_down_procedure():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.001]) == pytest.approx([0.5, 0.002])
    out = holm([0.2, math.nan, 0.9])
    assert out[0] == pytest.approx(0.4) and math.isnan(out[1]) and out[2] == pytest.approx(0.9)
    assert holm([0.6, 0.7, 0.8]) == pytest.approx([1.0, 1.0, 1.0])


def test_rank_sum_summaries_and_ranks():
    rng = np.random.default_rng(0)
    a, b = rng.normal(0, 1, 12), rng.normal(1, 1, 9)
    assert rank_sum(a, b) == pytest.approx(mannwhitneyu(a, b, method="exact").pvalue)
    assert rank_sum(np.arange(60.0), np.arange(60.0) + 20) == pytest.approx(
        mannwhitneyu(np.arange(60.0), np.arange(60.0) + 20, method="asymptotic").pvalue)  # large samples
    assert math.isnan(rank_sum([1.0], [1.0, 2.0]))
    assert rank_sum([1.0, math.inf, 2.0, 3.0], [0.5, 0.6, 0.7, 0.8]) == pytest.approx(2 / 70)  # inf ranks worst
    s = summarize([3.0, 1.0, 2.0, math.inf])
    assert s == {"n": 3, "n_invalid": 1, "mean": 2.0, "std": 1.0, "median": 2.0, "best": 1.0, "worst": 3.0}
    assert ranks({"a": 2.0, "b": 1.0, "c": 2.0, "d": math.nan}) == {"a": 2.5, "b": 1.0, "c": 2.5, "d": 4.0}
    assert average_ranks({"p": {"x": 1, "y": 2}, "q": {"x": 3, "y": 2, "z": 0}}) == {"x": 1.5, "y": 1.5}


def test_small_samples_are_not_called_significant_by_the_normal_approximation():
    # 3 runs against 3, completely separated: the normal approximation gives p = 0.0495, the exact p is 0.1
    assert rank_sum([1.0, 2.0, 3.0], [4.0, 5.0, 6.0]) == pytest.approx(0.1)
    assert rank_sum([1.0, 1.0, 2.0], [1.0, 1.0, 2.0]) == pytest.approx(1.0)


def test_vargha_delaney_a12():
    assert vd_a12([1.0, 2.0], [3.0, 4.0]) == 1.0 and vd_a12([3.0, 4.0], [1.0, 2.0]) == 0.0
    assert vd_a12([1.0, 3.0], [2.0, 2.0]) == 0.5 and vd_a12([1.0], [1.0]) == 0.5  # ties count half
    assert vd_a12([math.inf], [5.0]) == 0.0  # a run without a valid solution loses
    assert [effect_words(x) for x in (0.52, 0.6, 0.68, 0.1)] == ["negligible", "small", "medium", "large"]


def test_fisher_and_wilson_for_feasible_shares():
    assert fisher_share(10, 10, 0, 10) == pytest.approx(2 / 184756, rel=1e-9)  # 2 / C(20, 10)
    assert fisher_share(5, 10, 5, 10) == pytest.approx(1.0) and math.isnan(fisher_share(0, 0, 1, 2))
    lo, hi = wilson_interval(9, 10)
    assert lo == pytest.approx(0.5958, abs=1e-4) and hi == pytest.approx(0.9821, abs=1e-4)
    assert wilson_interval(0, 20)[0] == 0.0 and wilson_interval(20, 20)[1] == 1.0


def test_friedman_and_the_critical_difference():
    tables = {"p1": {"a": 1, "b": 2, "c": 3, "d": 4}, "p2": {"a": 1, "b": 3, "c": 2, "d": 4},
              "p3": {"a": 1, "b": 2, "c": 4, "d": 3}}
    f = friedman(tables)
    assert f["average_ranks"] == pytest.approx({"a": 1.0, "b": 7 / 3, "c": 3.0, "d": 11 / 3})
    assert f["statistic"] == pytest.approx(7.0) and f["p"] == pytest.approx(0.0719, abs=1e-4)
    assert f["cd"] == pytest.approx(2.569 * math.sqrt(20 / 18), abs=1e-3)  # Demšar's q_0.05 for k = 4
    assert friedman({"p1": {"a": 1, "b": 2}, "p2": {"a": 1, "b": 2}}) is None  # fewer than 3 labels
    assert cliques({"a": 1.0, "b": 1.5, "c": 3.5, "d": 4.0}, 1.0) == [["a", "b"], ["c", "d"]]


def test_progress_writes_a_line_when_piped():
    import io

    stream = io.StringIO()
    ticks = iter(range(100))
    with ProgressReport(3, "tables", "report", mode="auto", stream=stream, interval=1.0, clock=lambda: float(next(ticks))) as bar:
        for done in range(1, 4):
            bar.update(done)
    lines = stream.getvalue().splitlines()
    assert [line.split(",")[0] for line in lines] == ["report: 1/3 tables (33%)", "report: 2/3 tables (67%)", "report: 3/3 tables (100%)"]


def test_orderings_in_plain_words():
    costs = {"A": [1.0, 1.1, 1.2], "B": [2.0, 2.1, 2.2], "C": [3.0, 3.1, 3.2]}
    lines, facts = compare_orderings({"A": 0.1, "B": 0.2, "C": 0.3}, {"A": 1.1, "B": 2.1, "C": 3.1}, costs, 0.05, "Table 1")
    assert lines == ["Table 1: A < B < C; ours: A < B < C.", "The ordering agrees fully."]
    assert facts["identical"] and facts["pairs_agreeing"] == 3
    lines, facts = compare_orderings({"A": 0.3, "B": 0.2, "C": 0.1}, {"A": 1.1, "B": 2.1, "C": 3.1}, costs, 0.05, "Table 1")
    text = "\n".join(lines)
    assert "Table 1 has C lowest; our lowest is A" in text and "Both have" not in text
    assert "0 of 3 pairs are ordered as in Table 1." in text
    assert "- C vs A: Table 1 has C lower (0.1 vs 0.3); we find A lower (1.1 vs 3.1" in text
    # every p in the words is Holm-corrected over the pairs they test, and returned for a table
    extra = {tuple(t["pair"]): t for t in facts["extra_tests"]}
    assert set(extra) == {("A", "B"), ("A", "C"), ("B", "C")}
    assert [t["p_holm"] for t in extra.values()] == pytest.approx(holm([t["p"] for t in extra.values()]))
    assert f"Holm-corrected rank-sum p = {extra[('A', 'C')]['p_holm']:.3f}, not significant" in text
    lines, facts = compare_orderings({"A": 0.3, "B": 0.2, "C": 0.1}, {"A": 1.1, "B": 2.1, "C": 3.1}, costs, 0.05,
                                     "Table 1", tested={frozenset(("A", "C")): 0.04})
    assert "Holm-corrected rank-sum p = 0.040, significant" in "\n".join(lines)
    assert {tuple(t["pair"]) for t in facts["extra_tests"]} == {("A", "B"), ("B", "C")}
    lines, _ = compare_orderings({"A": 0.3, "B": 0.2, "C": 0.1}, {"A": 1.1, "B": 2.1, "C": 3.1}, costs, 0.05,
                                 "Table 1", tested={frozenset(("A", "C")): math.nan, frozenset(("A", "B")): 0.5,
                                                    frozenset(("B", "C")): 0.01})
    text = "\n".join(lines)
    assert "Holm-corrected rank-sum p = –, untested" in text and "p = 0.500, not significant" in text
    assert "p = 0.010, significant" in text
    lines, facts = compare_orderings({"A": 0.1, "B": 0.3, "C": 0.2}, {"A": 1.1, "B": 2.1, "C": 3.1}, costs, 0.05)
    assert "Both have A lowest." in lines and facts["pairs_agreeing"] == 2 and not facts["same_worst"]
    # our order sorted by our values, whatever the order of the labels
    lines, facts = compare_orderings({"A": 0.3, "B": 0.1, "C": 0.2}, {"A": 3.1, "B": 1.1, "C": 2.1}, costs, 0.05)
    assert lines == ["The paper: B < C < A; ours: B < C < A.", "The ordering agrees fully."]
    assert facts["our_order"] == facts["reference_order"] == ["B", "C", "A"] and facts["same_worst"]
    # a different best: the pair (their best, our best) is tested even where it is not a disagreeing pair
    lines, facts = compare_orderings({"A": 0.1, "B": 0.2, "C": 0.3}, {"A": 2.1, "B": 1.1, "C": 3.1}, costs, 0.05)
    assert facts["our_order"] == ["B", "A", "C"] and facts["same_worst"] and not facts["same_best"]
    assert {tuple(t["pair"]) for t in facts["extra_tests"]} == {("A", "B")}
    assert "Both have C highest." in lines


SWEEP = """
title = "sweep"
seed = 1
runs = 3
[termination]
iterations = 15
[[problems]]
name = "sphere"
label = "sphere"
dim = 3
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 10
termination = { iterations = 10 }
[sweep]
"algorithm.population_size" = [2, 10, 40]
"problem.dim" = [1, 3]
"""


def test_sweep_report_and_termination_override(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(textwrap.dedent(SWEEP))
    spec = load_experiment(path)
    tasks = plan(spec)
    assert {t.run_spec["termination"]["iterations"] for t in tasks} == {10}  # the algorithm's own cap
    report = run_experiment(spec, tmp_path / "out", workers=1, progress=False).read_text()
    assert "#### population_size (algorithm parameter)" in report and "#### dim (problem parameter)" in report
    # 3 runs per cell against 2 other rows: no Holm-corrected test can reach 0.05, so no winner is named
    assert "population_size=10 (base)" in report and "| population_size=40 |" in report and "**population_size" not in report
    assert report.count("**Verdict: no winner is named.** At these numbers of runs no test can reach significance") == 2
    assert "RS: iterations = 10" in report
    data = json.loads((tmp_path / "out" / "summary.json").read_text())
    groups = {g["name"]: g for g in data["sections"][0]["groups"]}
    assert [r["row"] for r in groups["algorithm.population_size"]["rows"]] == ["population_size=2", "population_size=10", "population_size=40"]
    assert groups["algorithm.population_size"]["best"] == "population_size=40"
    assert groups["algorithm.population_size"]["winner"] is None
    fes = [r["mean_fes"] for r in groups["algorithm.population_size"]["rows"]]
    assert fes == [2 * 11, 10 * 11, 40 * 11]
    base = [g["rows"][i] for g, i in ((groups["algorithm.population_size"], 1), (groups["problem.dim"], 1))]
    assert base[0]["final_costs"] == base[1]["final_costs"]  # one base cell, shared by both sweeps


def test_ucav_report_has_feasibility_and_path_figures(tmp_path, registry):
    if "ucav-case1" not in registry.problems:
        pytest.skip("the UCAV problem plugin is not installed")
    path = tmp_path / "ucav.toml"
    path.write_text(textwrap.dedent("""
        title = "tiny UCAV"
        runs = 2
        [termination]
        iterations = 4
        [[problems]]
        name = "ucav-case1"
        label = "case 1"
        [[algorithms]]
        name = "pppio"
        label = "PPPIO"
        population_size = 8
        [[algorithms]]
        name = "pso"
        label = "PSO"
        population_size = 8
    """))
    out = tmp_path / "out"
    report = run_experiment(load_experiment(path), out, workers=1, progress=False).read_text()
    assert "| feasible (95% CI) | re-check | p feasible (Fisher vs leader, Holm) |" in report and "Vargha–Delaney A12 vs leader" in report
    data = json.loads((out / "summary.json").read_text())
    rows = data["sections"][0]["groups"][0]["rows"]
    records = sorted((out / "records").rglob("run-*.json"))
    flags = [json.loads(f.read_text())["metrics"]["feasible"] for f in records]
    assert all(isinstance(v, bool) for v in flags) and len(flags) == 4
    assert sum(r["feasible_share"] * r["n"] for r in rows) == pytest.approx(sum(flags))
    figures = [f for f in data["sections"][0]["groups"][0]["figures"]]
    assert any("convergence" in f for f in figures) and len(figures) > 3  # plus the plugin's path figures
    for f in figures:
        assert (out / f).exists() and f in report


def test_p_values_in_tables_and_in_sentences():
    from metaswarm.experiments.report import _fmt_p, _p_is

    assert [_fmt_p(p) for p in (0.5, 0.0495, 0.00731, 1e-4, 9.9e-5, math.nan, None)] == [
        "0.500", "0.050", "0.0073", "0.0001", "<1e-4", "–", "–"]
    assert [_p_is(p) for p in (0.0495, 3e-7)] == ["p = 0.050", "p < 1e-4"]


TINY = """
title = "tiny"
seed = 3
runs = 2
[termination]
iterations = 3
[[problems]]
name = "sphere"
label = "sphere"
dim = 2
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 4
"""


def test_the_report_names_the_command_that_made_it(tmp_path, capsys):
    import shlex

    from metaswarm.cli.main import main

    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    out = tmp_path / "out"
    assert main(["experiment", str(spec), "--out", str(out), "--workers", "1", "--runs", "1"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("tiny: 1 runs (1 executed) in ") and printed[0].endswith(" s on 1 worker (this process)")
    assert printed[1] == f"report: {out / 'REPORT.md'}"
    made = shlex.join(["metaswarm", "experiment", str(spec), "--out", str(out), "--runs", "1", "--workers", "1"])
    assert f"Made by `{made}`." in (out / "REPORT.md").read_text()
    assert main(["experiment", str(spec), "--out", str(out), "--workers", "1", "--runs", "1", "--resume"]) == 0
    assert capsys.readouterr().out.startswith("tiny: 1 runs (0 executed, 1 reused) in ")
    assert f"Made by `{made} --resume`." in (out / "REPORT.md").read_text()


def test_the_command_line_a_report_quotes():
    import argparse

    from metaswarm.experiments.command import _command_line

    args = argparse.Namespace(out=None, runs=2, workers=None, dask="local", resume=False)
    assert _command_line("reproduce", "flight", args, ["--full"]) == "metaswarm reproduce flight --full --runs 2 --dask local"
    args = argparse.Namespace(out="my out", runs=None, workers=3, dask=None, resume=True)
    assert _command_line("reproduce", None, args, []) == "metaswarm reproduce --out 'my out' --workers 3 --resume"


FULL = """
title = "full"
seed = 4
runs = 4
[termination]
iterations = 6
[reports]
baseline = "RS"
[[problems]]
name = "sphere"
label = "sphere"
dim = 2
[[problems]]
name = "rastrigin"
label = "rastrigin"
dim = 2
[[problems]]
name = "ackley"
label = "ackley"
dim = 2
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 6
[[algorithms]]
name = "pso"
label = "PSO"
population_size = 6
[[algorithms]]
name = "pso"
label = "PSO small"
population_size = 3
[reference]
title = "the table"
source = "a made-up table"
statistic = "mean"
stand_in = "RS"
[reference.values.sphere]
RS = 0.1
PSO = 0.2
"PSO small" = 0.15
[reference.values.rastrigin]
RS = 0.3
PSO = 0.1
[reference.values.ackley]
RS = 0.2
PSO = 0.1
"""


def test_an_in_process_report_has_every_section_and_agrees_with_its_json(tmp_path):
    import json

    from metaswarm.experiments.report import _fmt, _fmt_p

    spec = tmp_path / "full.toml"
    spec.write_text(FULL)
    out = tmp_path / "out"
    text = run_experiment(load_experiment(spec), out, workers=1, progress=False).read_text()
    summary = json.loads((out / "summary.json").read_text())
    (section,) = summary["sections"]
    # the baseline table: every other row tested against RS, with the Vargha–Delaney A12 and a verdict
    assert "Tests of each algorithm against RS (the baseline)" in text
    # against the reference: both orderings in words, per problem, as the JSON has them
    ref = section["reference"]
    assert ref["title"] == "the table" and set(ref["problems"]) == {"sphere", "rastrigin", "ackley"}
    for facts in ref["problems"].values():
        ours = {k: v for k, v in facts["ours"].items()}
        assert facts["our_order"] == sorted(ours, key=ours.get)
        assert f"The table: {' < '.join(facts['reference_order'])}; ours: {' < '.join(facts['our_order'])}." in text
    problems = ref["problems"].values()
    assert ref["summary"] == {"same_best": sum(f["same_best"] for f in problems), "problems": 3,
                              "pairs_agreeing": sum(f["pairs_agreeing"] for f in problems),
                              "pairs": sum(f["pairs"] for f in problems)}
    # the pair the words need and no table tests (PSO vs PSO small on sphere) gets a table of its own
    (extra,) = ref["problems"]["sphere"]["extra_tests"]
    assert extra["pair"] == ["PSO", "PSO small"]
    assert "| pair | p (rank-sum) | p (Holm) | Vargha–Delaney A12 (first vs second) |" in text
    assert f"| PSO vs PSO small | {_fmt_p(extra['p'])} | {_fmt_p(extra['p_holm'])} | {extra['vd_a12']:.2f} |" in text
    # the stand-in table: every row not in the table (here RS alone) in RS's place
    assert "in RS's place" in text and list(ref["stand_in"]) == ["RS"]
    for p_label, facts in ref["stand_in"]["RS"].items():
        own = ref["problems"][p_label]
        assert facts["our_order"] == own["our_order"]
        assert (facts["same_best"], facts["same_worst"], facts["pairs_agreeing"], facts["pairs"]) == (
            own["same_best"], own["same_worst"], own["pairs_agreeing"], own["pairs"])
    # Friedman over the three problems, with its critical-difference figure on disk
    fried = section["friedman"]
    ranks = fried["average_ranks"]
    assert fried["problems"] == 3 and set(ranks) == {"RS", "PSO", "PSO small"} and sum(ranks.values()) == pytest.approx(6.0)
    assert fried["alpha"] == 0.05 and fried["labels"] == ["RS", "PSO", "PSO small"]
    assert "Friedman test over the 3 problems" in text and f"CD = {fried['cd']:.2f}" in text
    assert (out / fried["figure"]).read_bytes()[:4] == b"\x89PNG" and f"]({fried['figure']})" in text
    # every row of summary.csv is a row of its group's table, the same numbers and p-values
    import csv

    head = ("| algorithm | runs | mean | std | median | best | worst | mean FEs | mean time (s) | mean CPU (s) | "
            "p (rank-sum vs baseline) | p (Holm) | Vargha–Delaney A12 vs baseline | verdict |")
    assert text.count(head) == 3 and text.count("|---|" + "---:|" * 13) >= 3
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert len(rows) == 9 and {r["baseline"] for r in rows} == {"RS"}
    for p_label in ("sphere", "rastrigin", "ackley"):  # "ours" beside the table, in its columns
        mean = {r["row"]: float(r["mean"]) for r in rows if r["group"] == p_label}
        assert f"|  | ours (mean of 4 runs) | {' | '.join(_fmt(mean[a]) for a in ('RS', 'PSO', 'PSO small'))} |" in text
    for r in rows:
        best = r["winner"] == "True"
        name = (f"**{r['row']}**" if best else r["row"]) + (" (baseline)" if r["row"] == "RS" else "")
        stats = " | ".join(_fmt(float(r[k]), 3 if k == "std" else 4) for k in ("mean", "std", "median", "best", "worst"))
        line = f"| {name} | {r['n']} | {stats} | {float(r['mean_fes']):,.0f} |"
        assert line in text, line
        if r["row"] != "RS":
            vd_a12 = float(r["vd_a12"])
            tail = f" | {_fmt_p(float(r['p_value']))} | {_fmt_p(float(r['p_holm']))} | {vd_a12:.2f} ("
            assert any(l.startswith(line) and tail in l and l.endswith(f" | {r['verdict']} |")
                       for l in text.splitlines()), (line, tail)
        else:
            assert any(l.startswith(line) and l.endswith(" |  |  |  | baseline |") for l in text.splitlines())


def test_reproduce_hands_the_bundled_file_its_default_out_and_command_line(monkeypatch):
    import metaswarm.experiments.command as command
    from metaswarm.cli.main import main
    from metaswarm.registry import get_registry

    calls = []
    monkeypatch.setattr(command, "execute", lambda path, args, **kw: calls.append((path, kw)) or 0)
    assert main(["reproduce", "flight"]) == 0
    assert main(["reproduce", "flight", "--full", "--workers", "2"]) == 0
    (quick_path, quick), (full_path, full) = calls
    assert quick_path == full_path == get_registry().experiment("flight").path
    assert quick["quick"] is True and str(quick["default_out"]) == "results/flight"
    assert quick["command_line"] == "metaswarm reproduce flight"
    assert full["quick"] is False and str(full["default_out"]) == "results/flight-full"
    assert full["command_line"] == "metaswarm reproduce flight --full --workers 2"


def test_quick_runs_each_cell_its_quick_number_of_times(tmp_path, capsys):
    from metaswarm.cli.main import main

    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY.replace("runs = 2", "runs = 3\nquick_runs = 1"))
    assert main(["experiment", str(spec), "--out", str(tmp_path / "q"), "--workers", "1", "--quick"]) == 0
    assert capsys.readouterr().out.startswith("tiny: 1 runs (1 executed)")
    assert main(["experiment", str(spec), "--out", str(tmp_path / "f"), "--workers", "1"]) == 0
    assert capsys.readouterr().out.startswith("tiny: 3 runs (3 executed)")


def test_friedman_needs_two_problems_and_three_common_labels():
    from metaswarm.experiments.stats import friedman

    two = {"p1": {"A": 1.0, "B": 2.0, "C": 3.0}, "p2": {"A": 1.5, "B": 2.5, "C": 0.5, "D": 9.0}}
    result = friedman(two)
    assert result is not None and result["problems"] == 2 and set(result["labels"]) == {"A", "B", "C"}
    assert result["average_ranks"] == {"A": 1.5, "B": 2.5, "C": 2.0}
    assert friedman({"p1": two["p1"]}) is None
    assert friedman({"p1": {"A": 1.0, "B": 2.0}, "p2": {"A": 2.0, "B": 1.0}}) is None


def test_the_critical_difference_diagram_draws_the_axis_the_cd_bar_the_labels_and_the_cliques(monkeypatch):
    import metaswarm.base.plotting as plotting
    from matplotlib.colors import to_hex

    from metaswarm.experiments.critical_difference import plot_critical_difference

    drawn = {}
    monkeypatch.setattr(plotting, "save_figure", lambda fig, path, **kw: drawn.update(fig=fig, kw=kw) or path)
    ranks = {"A": 1.2, "B": 1.9, "C": 3.4, "D": 3.5}
    plot_critical_difference(ranks, 1.0, "cd.png", title="t")
    ax = drawn["fig"].axes[0]
    texts = [t.get_text() for t in ax.texts]
    assert texts[:4] == ["1", "2", "3", "4"] and "CD = 1.00" in texts
    assert {"A (1.20)", "B (1.90)", "C (3.40)", "D (3.50)"} <= set(texts) and len(texts) == 4 + 1 + 4
    assert all(t.get_va() == "bottom" for t in ax.texts[:5]) and ax.get_title() == "t"
    lines = [(l.get_xdata().tolist(), l.get_ydata().tolist(), to_hex(l.get_color()), l.get_linewidth()) for l in ax.lines]
    assert ([1, 2.0], [1.1, 1.1], "#d1495b", 2.0) in lines  # the CD bar, from rank 1
    leaders = [l for l in lines if l[2] == "#1b6ca8"]
    assert len(leaders) == 4 and all(l[3] == 0.8 for l in leaders)
    bars = sorted((l[0] for l in lines if l[2] == "#000000" and l[3] == 3.0), key=lambda x: x[0])
    assert bars == [[1.2 - 0.03, 1.9 + 0.03], [3.4 - 0.03, 3.5 + 0.03]]  # the groups the test cannot tell apart
    axis = ax.collections[0].get_segments()[0]
    assert axis[0].tolist() == [1.0, 0.0] and axis[1].tolist() == [4.0, 0.0]
    assert drawn["kw"]["bbox_inches"] == "tight"
