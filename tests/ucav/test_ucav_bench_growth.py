"""The waypoint-growth part of ``benchmarks/bench_ucav.py``: its populations, its sample count and a
tiny run of its table (the figures themselves are timings, not checked here)."""

import json
from pathlib import Path

import numpy as np
import pytest

from metaswarm import get_registry
from tests.scripts import load_script, refusal

bench = load_script("benchmarks/bench_ucav.py")


def test_growth_populations_lie_in_the_box_and_the_converged_one_keeps_its_length():
    lengths = {}
    for D in (10, 80):
        p = get_registry().make_problem("ucav-case1", waypoints=D)
        pops = bench.growth_populations(p, 20)
        for X in pops.values():
            assert X.shape == (20, p.dimension) and np.all((X >= p.lower) & (X <= p.upper))
        lengths[D] = bench.samples_per_path(p, pops["converged"])
        assert bench.samples_per_path(p, pops["random"]) > lengths[D]   # random paths zigzag
    assert lengths[80] < 1.6 * lengths[10]                              # the same smooth shape at every D


def test_samples_per_path_counts_the_pieces_and_the_last_point():
    p = get_registry().make_problem("ucav-case1", waypoints=1)
    X = p.lower + 0.5 * (p.upper - p.lower)
    W = p.polylines(X[None])[0]
    L = np.linalg.norm(np.diff(W, axis=0), axis=1)
    expected = sum(max(1, int(np.ceil(length / p.sample_step))) for length in L) + 1
    assert bench.samples_per_path(p, X[None]) == expected


def test_the_growth_table_has_a_row_per_population_and_waypoint_count(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(bench, "WAYPOINT_COUNTS", (2, 4))
    out = tmp_path / "growth.json"
    code = bench.main(["--waypoints-only", "--rounds", "5", "--size", "4", "--json", str(out)])
    text = capsys.readouterr().out
    rows = json.loads(out.read_text())
    assert {(r["population"], r["D"]) for r in rows} == {(k, D) for k in ("random", "converged") for D in (2, 4)}
    first = [r for r in rows if r["D"] == 2]
    assert all(r["time_ratio"] == 1.0 and r["samples_ratio"] == 1.0 for r in first)
    assert all(r["us_per_path"] > 0 and r["samples_per_path"] > 0 for r in rows)
    assert ("ok" in text.splitlines()[-1]) == (code == 0)


@pytest.mark.slow
def test_the_side_by_side_workers_answer_every_case_and_agree_on_the_costs():
    """``--against``: one worker per tree, every case timed in both in turn; two workers of the
    same tree give the same digests, and the report has a row per population and size (the
    figures are timings, not checked)."""
    here = Path(bench.__file__).resolve().parent.parent
    lines, same = bench.side_by_side(here, 4)
    assert same and lines[-1] == "the same costs in both trees"
    fixed = lines[lines.index(next(x for x in lines if x.startswith("fixed cost per call"))) + 1:][:2]
    assert [row.split()[0] for row in fixed] == ["converged", "random"]
    start = lines.index("paths/s of UcavProblem.total") + 3
    rows = [line.split() for line in lines[start:start + 2 * len(bench.THROUGHPUT_SIZES)]]
    assert [(r[0], int(r[1])) for r in rows] == [(label, n) for label in ("random", "converged")
                                                 for n in bench.THROUGHPUT_SIZES]
    assert all(float(r[4].rstrip("×")) > 0 for r in rows)


@pytest.mark.parametrize("argv, message", [
    (["--against", "/nonexistent-tree"], "not a checkout of this project"),
    (["--rounds", "0"], "--rounds must be at least 1"),
    (["--size", "-3"], "--size must be at least 1"),
    (["--memory-paths", "-1"], "--memory-paths must be 0 (skip) or more"),
])
def test_bad_arguments_are_refused_before_any_work(argv, message, capsys):
    assert message in refusal(bench.main, argv, capsys)
