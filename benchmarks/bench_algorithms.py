"""Time each algorithm per generation: the framework against a hand-written numpy loop.

    python benchmarks/bench_algorithms.py                  # pso, de, pio, pppio; sphere, rastrigin
    python benchmarks/bench_algorithms.py --rounds 9 --mealpy-python .venv-mealpy/bin/python

For every algorithm and problem (d = 30, Np = 50, 500 generations, bounds [−5.12, 5.12]) it
runs the registered algorithm (the ``literal`` reading set: scalar ``rand``, ``clip``) and the loop of the same
name in ``benchmarks/bare.py``, which makes the same numpy calls and random draws, so both
give the same best cost (checked every round). Runs are interleaved (bare first in even
rounds, framework first in odd ones), one seed per round; the table shows the median time per
generation of each and the median of the per-round ratios framework / bare.

``--against TREE`` runs the same benchmark on this tree and on another checkout of the project
(e.g. ``git worktree add /tmp/base main``), in alternated processes (``--runs`` of each), and
shows each tree's median ratio side by side.

mealpy 3.0.3 pins numpy <= 1.26, so it cannot share this environment (numpy 2): with
``--mealpy-python`` (or ``METASWARM_MEALPY_PYTHON``) naming the Python of another virtual
environment that has mealpy, its PSO and DE are timed there, in a subprocess, once per round.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bare  # noqa: E402

from metaswarm import MaxIterations, get_registry  # noqa: E402

#: mealpy's counterparts of our PSO (A15) and DE (A16), with the same hyperparameters.
MEALPY_SCRIPT = r"""
import json, sys, time
import numpy as np
from mealpy import DE, PSO, FloatVar

d, n, generations, seed = (int(a) for a in sys.argv[1:5])
problems = sys.argv[5].split(",")
clock = time.process_time if sys.argv[6] == "cpu" else time.perf_counter
functions = {
    "sphere": lambda x: float(np.sum(x * x)),
    "rastrigin": lambda x: float(10.0 * x.size + np.sum(x * x - 10.0 * np.cos(2.0 * np.pi * x))),
}
makers = {
    "pso": lambda: PSO.OriginalPSO(epoch=generations, pop_size=n, c1=1.49618, c2=1.49618, w=0.7298),
    "de": lambda: DE.OriginalDE(epoch=generations, pop_size=n, wf=0.5, cr=0.9, strategy=0),
}
out = {}
for name, make in makers.items():
    for prob in problems:
        problem = {"obj_func": functions[prob], "bounds": FloatVar(lb=[-5.12] * d, ub=[5.12] * d),
                   "minmax": "min", "log_to": None}
        model = make()
        t0 = clock()
        model.solve(problem, seed=seed)
        out[f"{name}/{prob}"] = (clock() - t0) / generations * 1e6
print(json.dumps(out))
"""


CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
clock = CLOCKS["wall"]


def time_framework(optimizer, problem, generations: int, seed: int) -> tuple[float, float]:
    t0 = clock()
    result = optimizer.run(problem, MaxIterations(generations), seed=seed)
    return clock() - t0, result.best_cost


def time_bare(loop, problem, population: int, generations: int, seed: int) -> tuple[float, float]:
    t0 = clock()
    best, _ = loop(problem.function, problem.lower, problem.upper, population, generations, seed)
    return clock() - t0, best


def time_mealpy(python: str, args, seed: int) -> dict[str, float]:
    cmd = [python, "-c", MEALPY_SCRIPT, str(args.dim), str(args.population), str(args.generations), str(seed),
           ",".join(args.problems), args.clock]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"mealpy run failed ({python}):\n{done.stderr.strip()}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def strip_option(argv: list[str], name: str) -> list[str]:
    """``argv`` without ``name VALUE`` (or ``name=VALUE``)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == name:
            skip = True
        elif not a.startswith(name + "="):
            out.append(a)
    return out


def side_by_side(other: Path, runs: int, forwarded: list[str]) -> int:
    """This benchmark (with the ``forwarded`` options) on this tree's package and on that of
    ``other`` (put first on the path), ``runs`` alternated processes each: per algorithm and
    problem, the median over the runs of each tree's median ratio framework / bare."""
    import tempfile

    here = Path(__file__).resolve().parent.parent
    ratios: dict[str, dict[tuple[str, str], list[float]]] = {"this": {}, "other": {}}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "figures.json"
        for r in range(runs):
            for label in (("this", "other") if r % 2 == 0 else ("other", "this")):
                root = here if label == "this" else other.resolve()
                env = dict(os.environ, PYTHONPATH=os.pathsep.join(str(root / d) for d in ("", "plugins", "problems")))
                subprocess.run([sys.executable, str(Path(__file__).resolve()), *strip_option(forwarded, "--json"),
                                "--json", str(out)], capture_output=True, text=True, cwd=root, env=env, check=True)
                for row in json.loads(out.read_text()):
                    ratios[label].setdefault((row["algorithm"], row["problem"]), []).append(row["ratio"])
    med = statistics.median
    print(f"framework / bare, median over {runs} alternated runs of each tree (per run: {' '.join(forwarded)}); "
          f"this tree: {here}, other: {other}")
    print(f"{'algorithm':<10}{'problem':<11}{'this':>8}{'other':>8}   runs of this")
    for (alg, prob), mine in ratios["this"].items():
        theirs = ratios["other"].get((alg, prob), [math.nan])
        print(f"{alg:<10}{prob:<11}{med(mine):>7.2f}×{med(theirs):>7.2f}×   {min(mine):.2f}–{max(mine):.2f}×")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algorithms", type=lambda s: s.split(","), default=list(bare.LOOPS))
    parser.add_argument("--problems", type=lambda s: s.split(","), default=["sphere", "rastrigin"])
    parser.add_argument("--dim", type=int, default=30)
    parser.add_argument("--population", type=int, default=50)
    parser.add_argument("--generations", type=int, default=500)
    parser.add_argument("--rounds", type=int, default=5, help="rounds (at least 5 for the reported medians)")
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="wall",
                        help="wall time (default) or this process's CPU time, steadier on a busy machine")
    parser.add_argument("--mealpy-python", default=os.environ.get("METASWARM_MEALPY_PYTHON"),
                        help="Python of a virtual environment with mealpy 3.0.3 installed")
    parser.add_argument("--max-ratio", type=float, default=None,
                        help="exit with status 1 if a median ratio framework/bare exceeds this")
    parser.add_argument("--json", type=Path, default=None, help="also write the figures to this file")
    parser.add_argument("--against", type=Path, default=None, metavar="TREE",
                        help="the same benchmark on this tree and on another checkout TREE, in alternated processes")
    parser.add_argument("--runs", type=int, default=6, help="processes per tree with --against (default 6)")
    args = parser.parse_args(argv)
    if args.against is not None:
        forwarded = [a for a in (argv if argv is not None else sys.argv[1:])]
        return side_by_side(args.against, args.runs, strip_option(strip_option(forwarded, "--against"), "--runs"))
    global clock
    clock = CLOCKS[args.clock]

    registry = get_registry()
    unknown = [a for a in args.algorithms if a not in bare.LOOPS]
    if unknown:
        parser.error(f"no bare loop for {', '.join(unknown)}; choose from {', '.join(bare.LOOPS)}")
    problems = {p: registry.make_problem(p, dim=args.dim) for p in args.problems}
    cases = [(a, p) for a in args.algorithms for p in args.problems]
    optimizers = {a: registry.make_algorithm(a, population_size=args.population, readings="literal")
                  for a in args.algorithms}
    times = {c: {"bare": [], "framework": [], "ratio": []} for c in cases}
    mealpy_times: dict[str, list[float]] = {}

    for alg, prob in cases:  # warm-up, not timed: first calls, caches
        time_bare(bare.LOOPS[alg], problems[prob], args.population, 10, 0)
        time_framework(optimizers[alg], problems[prob], 10, 0)

    for r in range(args.rounds):
        seed = 1000 + r
        for case in cases:
            alg, prob = case
            problem = problems[prob]
            runs = [
                ("bare", lambda: time_bare(bare.LOOPS[alg], problem, args.population, args.generations, seed)),
                ("framework", lambda: time_framework(optimizers[alg], problem, args.generations, seed)),
            ]
            if r % 2:
                runs.reverse()
            bests = {}
            for label, run in runs:
                elapsed, bests[label] = run()
                times[case][label].append(elapsed / args.generations * 1e6)
            if bests["bare"] != bests["framework"]:
                raise SystemExit(f"{alg} on {prob}: bare loop and framework disagree ({bests['bare']} vs {bests['framework']})")
            times[case]["ratio"].append(times[case]["framework"][-1] / times[case]["bare"][-1])
        if args.mealpy_python:
            for key, us in time_mealpy(args.mealpy_python, args, seed).items():
                mealpy_times.setdefault(key, []).append(us)

    med = statistics.median
    header = f"{'algorithm':<10}{'problem':<11}{'bare µs/gen':>12}{'framework µs/gen':>18}{'ratio':>8}"
    if mealpy_times:
        header += f"{'mealpy µs/gen':>15}{'mealpy/bare':>13}"
    print(f"d = {args.dim}, Np = {args.population}, {args.generations} generations, {args.rounds} rounds (medians), "
          f"{args.clock} clock")
    print(header)
    rows, worst = [], 0.0
    for case in cases:
        alg, prob = case
        b, f, ratio = med(times[case]["bare"]), med(times[case]["framework"]), med(times[case]["ratio"])
        worst = max(worst, ratio)
        line = f"{alg:<10}{prob:<11}{b:>12.1f}{f:>18.1f}{ratio:>7.2f}×"
        row = {"algorithm": alg, "problem": prob, "bare_us": b, "framework_us": f, "ratio": ratio}
        m = mealpy_times.get(f"{alg}/{prob}")
        if m:
            ratios = [mu / bu for mu, bu in zip(m, times[case]["bare"])]
            line += f"{med(m):>15.1f}{med(ratios):>12.1f}×"
            row.update(mealpy_us=med(m), mealpy_ratio=med(ratios))
        print(line)
        rows.append(row)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    if args.max_ratio is not None and worst > args.max_ratio:
        print(f"worst ratio {worst:.2f} exceeds --max-ratio {args.max_ratio}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
