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
