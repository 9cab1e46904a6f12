"""``benchmarks/bench_grid.py``: its three costs (the vectorised one gives the compiled one's costs
bit for bit), a tiny run of its table and of its side-by-side report, and its refusals (the
figures themselves are timings, not checked here)."""

from pathlib import Path

import numpy as np
import pytest

from tests.scripts import load_script, refusal

bench = load_script("benchmarks/bench_grid.py")


def test_the_vectorised_cost_is_the_compiled_one_on_its_own_cost_model():
    costs = bench.problems()
    grid, vectorised = costs["grid"], costs["vectorised"]
    assert vectorised.cost is not grid.cost and type(vectorised.cost.terrain) is bench.VectorisedGridTerrain
    assert type(grid.cost.terrain) is bench.GridTerrain
    rng = np.random.default_rng(5)
    X = grid.lower + rng.random((60, grid.dimension)) * (grid.upper - grid.lower)
    D = grid.dimension // 2
    X[30:, D:] = grid.upper[D:] - rng.random((30, D)) * 0.05 * (grid.upper[D:] - grid.lower[D:])   # high paths
    a, b = grid.evaluate(X), vectorised.evaluate(X)
    np.testing.assert_array_equal(a.costs, b.costs)
    np.testing.assert_array_equal(a.ineq, b.ineq)
    assert (a.ineq[:, 1] > 0).any() and (a.ineq[:, 1] == 0).any()      # under the terrain and clear


def test_the_table_has_a_row_per_population(capsys, monkeypatch):
    monkeypatch.setattr(bench, "CONVERGE_ITERATIONS", 2)
    rows = bench.measure(size=4, rounds=1)
    assert [r["population"] for r in rows] == ["random", "converged"]
    for r in rows:
        assert r["grid_over_eq1"] == r["grid_ms"] / r["eq1_ms"] and r["vectorised_over_grid"] > 0
        assert r["grid_paths_per_s"] > 0
    assert bench.main(["--quick", "--size", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("population 3, 3 rounds") and [l.split()[0] for l in lines[2:]] == ["random", "converged"]
    assert bench.main(["--rounds", "2", "--size", "3"]) == 0
    assert capsys.readouterr().out.startswith("population 3, 2 rounds")


@pytest.mark.slow
def test_side_by_side_with_the_same_tree_reports_both_populations_and_the_same_costs():
    """``--against``: one worker per tree, every cost timed in both in turn; two workers of the
    same tree give the same digests, and the report has a row per population (the figures are
    timings, not checked)."""
    here = Path(bench.__file__).resolve().parent.parent
    lines, same = bench.side_by_side(here, 4)
    assert same and lines[-1] == "the same costs in both trees"
    rows = [line.split() for line in lines[3:5]]
    assert [r[0] for r in rows] == ["random", "converged"]
    assert all(float(x) > 0 for r in rows for x in r[1:7]) and all(r[7].endswith("×") for r in rows)


@pytest.mark.parametrize("argv, message", [
    (["--against", "/nonexistent-tree"], "not a checkout of this project"),
    (["--rounds", "0"], "--rounds and --size must be at least 1"),
    (["--size", "-3"], "--rounds and --size must be at least 1"),
])
def test_bad_arguments_are_refused_before_any_work(argv, message, capsys):
    assert message in refusal(bench.main, argv, capsys)


@pytest.mark.slow
def test_a_tree_without_the_packages_is_refused_and_a_broken_one_stops_with_one_line(tmp_path, capsys):
    """A folder with empty package folders is no checkout (this checkout's packages would stand in
    for them); a tree whose package fails to import stops its worker: one line, exit 1."""
    (tmp_path / "metaswarm").mkdir()
    (tmp_path / "problems" / "metaswarm_ucav").mkdir(parents=True)
    assert "not a checkout of this project" in refusal(bench.main, ["--against", str(tmp_path)], capsys)
    (tmp_path / "metaswarm" / "__init__.py").write_text("")
    (tmp_path / "problems" / "metaswarm_ucav" / "__init__.py").write_text("raise ImportError('a broken tree')\n")
    assert bench.main(["--against", str(tmp_path), "--rounds", "4"]) == 1
    err = capsys.readouterr().err
    assert f"--against {tmp_path}: the other tree's worker stopped before it started" in err.splitlines()[-1]
