"""The bare-numpy reference loops of the benchmark compute exactly what the framework computes."""

import numpy as np
import pytest

from metaswarm import MaxIterations, get_registry
from tests.scripts import load_script


def _load(name):
    return load_script(f"benchmarks/{name}.py")


bare = _load("bare")


@pytest.mark.parametrize("name", sorted(bare.LOOPS))
@pytest.mark.parametrize("problem", ["sphere", "rastrigin"])
def test_bare_loop_equals_the_framework_for_the_same_seed(name, problem):
    p = get_registry().make_problem(problem, dim=6)
    best, best_x = bare.LOOPS[name](p.function, p.lower, p.upper, 12, 40, 5)
    r = get_registry().make_algorithm(name, population_size=12, readings="literal").run(p, MaxIterations(40), seed=5)
    assert best == r.best_cost and np.array_equal(best_x, r.best_x)


def test_benchmark_prints_a_row_per_algorithm_and_problem(capsys, tmp_path):
    bench = _load("bench_algorithms")
    out_json = tmp_path / "bench.json"
    code = bench.main(["--rounds", "1", "--generations", "5", "--dim", "3", "--population", "8", "--json", str(out_json)])
    assert code == 0
    lines = capsys.readouterr().out.splitlines()
    for name in bare.LOOPS:
        for problem in ("sphere", "rastrigin"):
            assert any(line.split()[:2] == [name, problem] for line in lines)
    rows = __import__("json").loads(out_json.read_text())
    assert len(rows) == 2 * len(bare.LOOPS) and all(r["bare_us"] > 0 and r["ratio"] > 0 for r in rows)
