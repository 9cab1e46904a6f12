"""An experiment's [claim] (parsed with clear errors, stated in plain words) and [reports] shares columns."""

import textwrap

import pytest

from metaswarm.base.errors import ConfigError
from metaswarm.experiments import load_experiment
from metaswarm.experiments.report import GroupReport, RowStats, _group_markdown, claim_markdown

SPEC = """
title = "claim"
runs = 5
[termination]
evaluations = 200
[[problems]]
name = "sphere"
label = "a"
dim = 2
[[problems]]
name = "sphere"
label = "b"
dim = 3
[[algorithms]]
name = "random_search"
label = "RS"
[[algorithms]]
name = "pso"
label = "PSO"
[claim]
title = "their claim"
best = "PSO"
"""


def write(tmp_path, text):
    path = tmp_path / "exp.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_claims_parse_and_unknown_labels_are_one_line_errors(tmp_path):
    spec = load_experiment(write(tmp_path, SPEC + 'problem = "a"\n'))
    assert spec.sections[0].claim.best == "PSO" and spec.sections[0].claim.problem == "a"
    with pytest.raises(ConfigError, match="claim: unknown algorithm label 'DE'"):
        load_experiment(write(tmp_path, SPEC.replace('best = "PSO"', 'best = "DE"')))
    with pytest.raises(ConfigError, match="claim: unknown problem label 'c'"):
        load_experiment(write(tmp_path, SPEC + 'problem = "c"\n'))
    with pytest.raises(ConfigError, match="claim"):
        load_experiment(write(tmp_path, SPEC + "colour = 1\n"))


def row(label, costs):
    from metaswarm.experiments.stats import summarize

    c = list(map(float, costs))
    return RowStats(label, "p", label, c, summarize(c), 0, 0, 0, 0, 0, 0, feasible_share=None, feasible_runs=None,
                    feasible_ci=None, best_x=None, best_seed=None, best_record=None)


def test_the_claim_holds_in_part_or_not_by_the_tests(tmp_path):
    section = load_experiment(write(tmp_path, SPEC + 'problem = "a"\n')).sections[0]
    low, mid, high = [1, 2, 3, 4, 5], [1.5, 2.5, 3.5, 4.5, 5.5], [10, 11, 12, 13, 14]
    groups = [GroupReport("a", "a", [row("RS", high), row("PSO", low)], "PSO"),
              GroupReport("b", "b", [row("RS", mid), row("PSO", high)], "RS")]
    md, facts = claim_markdown(section, groups)
    assert facts["problems"]["a"]["verdict"] == "holds in part"          # RS on b does not differ
    assert facts["problems"]["a"]["no_difference"] == ["RS on b"]
    assert set(facts["problems"]["a"]["higher"]) == {"RS on a", "PSO on b"}
    assert "**PSO on a** ranks 1 of 4 cells" in "\n".join(md)
    text = "\n".join(md)
    assert "- no significant difference at 0.05: RS on b (median 3.5, rank-sum p = 0.690)" in text
    assert "- significantly higher: " in text and "RS on a (median 12)" in text and "PSO on b (median 12)" in text
    assert facts["problems"]["a"]["lower"] == [] and facts["problems"]["a"]["cells"] == 4
    groups[1].rows[0] = row("RS", [0.1, 0.2, 0.3, 0.4, 0.5])
    md, facts = claim_markdown(section, groups)
    assert facts["problems"]["a"]["verdict"] == "does not hold" and facts["problems"]["a"]["rank"] == 2
    assert facts["problems"]["a"]["lower"] == ["RS on b"]
    assert "- significantly lower: RS on b (median 0.3, rank-sum p = " in "\n".join(md)
    groups[1].rows[0] = row("RS", high)
    _, facts = claim_markdown(section, groups)
    assert facts["problems"]["a"]["verdict"] == "holds"


def test_share_columns_show_boolean_metrics_as_percentages(tmp_path):
    section = load_experiment(write(tmp_path, SPEC + '[reports]\nshares = ["cuts_terrain"]\n')).sections[0]
    a, b = row("RS", [1, 2, 3]), row("PSO", [4, 5, 6])
    a.shares, b.shares = {"cuts_terrain": 1 / 3}, {"cuts_terrain": None}
    md = "\n".join(_group_markdown(section, GroupReport("a", "a", [a, b], "RS"), False, False))
    assert "| cuts_terrain |" in md
    lines = [line for line in md.splitlines() if line.startswith("| RS") or line.startswith("| PSO")]
    assert "| 33% |" in lines[0] and "| – |" in lines[1]
