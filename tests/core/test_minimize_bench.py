"""The benchmark table of docs/your-function.md is benchmarks/bench_minimize.py's: its rows have the
benchmark's columns, and every "target met" follows from the row's own figures."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_minimize  # noqa: E402


def table_rows():
    text = (ROOT / "docs" / "your-function.md").read_text()
    return [line for line in text.splitlines() if re.match(r"\| (sphere|ellipsoid|rosenbrock|rastrigin|ackley|"
                                                          r"griewank) \| \d+ \|", line)]


def test_the_docs_table_verdicts_follow_from_its_figures():
    rows = table_rows()
    assert {r.split("|")[1].strip() for r in rows} == set(bench_minimize.FUNCTIONS)
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        name, ours_err, ours_fes, de_err, de_fes, met = cells[0], *cells[3:7], cells[-1]
        ours_err, de_err = float(ours_err), float(de_err)
        ours_fes, de_fes = float(ours_fes.replace(",", "")), float(de_fes.replace(",", ""))
        if bench_minimize.FUNCTIONS[name][1]:
            expected = ours_err <= max(1e-8, de_err) and ours_fes <= de_fes
        else:
            expected = ours_err <= de_err
        assert met == ("yes" if expected else "no"), row


def test_one_run_of_each_method_reports_error_and_evaluations():
    for method in bench_minimize.METHODS:
        m, name, d, seed, fun, nfev = bench_minimize.one_run((method, "sphere", 2, 0))
        assert (m, name, d, seed) == (method, "sphere", 2, 0) and 0 <= fun < 1e-8 and nfev > 0
    f, bounds = bench_minimize.make_function("rastrigin", 3)
    assert f(bench_minimize.shift(3, 5.12)) == 0.0 and len(bounds) == 3
