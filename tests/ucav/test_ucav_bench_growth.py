"""The waypoint-growth part of ``benchmarks/bench_ucav.py``: its populations, its sample count and a
tiny run of its table (the figures themselves are timings, not checked here)."""

import json

import numpy as np

from metaswarm import get_registry
from tests.scripts import load_script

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
