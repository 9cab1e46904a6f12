"""``metaswarm coco`` sizes its suite from its options before any run (metaswarm.tools.sizing):
a range of instances is checked before it is expanded, and the runs against METASWARM_MAX_RUNS."""

import pytest

from tests.core.test_cli_hardening import refused


@pytest.mark.parametrize("options, words", [
    (["--instances", "1-1000000000000"], "--instances '1-1000000000000' is invalid: 1-1000000000000 is outside 1-10000"),
    (["--functions", "1-99999999999999999"], "--functions '1-99999999999999999' is invalid: "
                                             "1-99999999999999999 is outside 1-24"),
    (["--dims", "2-1000000000000"], "--dims '2-1000000000000' is invalid: 2-1000000000000 is outside 1-40"),
    (["--dims", "4"], "--dims: 4 is not available; choose from 2, 3, 5, 10, 20, 40"),
    (["--instances", "1" * 40], "give numbers and ranges such as 1-5,8"),
    (["--workers", "1000000000000"], "--workers 1,000,000,000,000: the coco suite would do"),
])
def test_coco_refuses_an_oversized_suite_at_once(options, words, capsys, tmp_path):
    out = tmp_path / "out"
    line = refused(["coco", "cmaes", "--out", str(out), "--no-cocopp", "--quiet", *options], capsys, seconds=10)
    assert words in line
    assert not out.exists()


def test_coco_runs_obey_metaswarm_max_runs(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("METASWARM_MAX_RUNS", "50")
    line = refused(["coco", "cmaes", "pso", "--dims", "2,3", "--functions", "1-5", "--instances", "1-3",
                    "--out", str(tmp_path / "out"), "--quiet"], capsys, seconds=10)
    assert "the coco suite plans 60 runs, over the limit of 50; lower runs, or set METASWARM_MAX_RUNS" in line


def test_a_suite_files_range_is_checked_before_it_is_expanded(capsys, tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text('algorithms = ["random_search"]\ninstances = "1-1000000000000"\n')
    out = tmp_path / "out"
    line = refused(["coco", "--suite", str(suite), "--out", str(out), "--quiet"], capsys, seconds=10)
    assert "instances: 1-1000000000000 is out of range 1-10000" in line
    assert not out.exists()


def _suite(argv):
    import argparse

    from metaswarm.registry import get_registry
    from metaswarm_coco.command import suite_from_args

    parser = argparse.ArgumentParser()
    get_registry().command("coco").configure(parser)
    return suite_from_args(parser.parse_args(argv))


def test_constraint_handling_sets_every_algorithms_method_on_the_constrained_suite():
    suite = _suite(["cmaes", "jade", "--suite", "bbob-constrained", "--constraint-handling", "epsilon",
                    "--functions", "30-54"])
    assert suite.functions == tuple(range(30, 55))  # the constrained suite's 54 functions, not bbob's 24
    assert [suite.handling_of(label)["constraint_handling"] for label in suite.labels] == ["epsilon", "epsilon"]
    own = _suite(["--suite", "bbob-constrained"])   # without the option: the suite file's methods
    assert {own.handling_of(label).get("constraint_handling", "feasibility") for label in own.labels} == {
        "feasibility", "epsilon"}


@pytest.mark.parametrize("argv, words", [
    (["cmaes", "--constraint-handling", "epsilon"], "--constraint-handling applies to a constrained suite "
                                                    "(--suite bbob-constrained); the bbob suite has no constraints"),
    (["cmaes", "--suite", "bbob-constrained", "--constraint-handling", "no_such"], "no_such"),
])
def test_constraint_handling_is_refused_where_it_cannot_apply(argv, words, capsys, tmp_path):
    line = refused(["coco", *argv, "--out", str(tmp_path / "out"), "--quiet"], capsys, seconds=10)
    assert words in line
