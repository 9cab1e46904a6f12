"""bbob-constrained: metaswarm's constrained algorithms beside pycma's augmented Lagrangian.

    python benchmarks/bench_coco_constrained.py [--out results/bench-coco-constrained] [--workers 2]
        [--dims 2,5,10] [--functions 1-54] [--instances 1-2] [--budget-multiplier 1000]
        [--algorithms cmaes-feasibility,cmaes-epsilon] [--figures DIR] [--resume]

The metaswarm arms are algorithms of the bundled suite ``bbob-constrained``
(``problems/metaswarm_coco/experiments/bbob-constrained.toml``, chosen by label with
``--algorithms``), run by ``metaswarm_coco.command.run_suite`` as ``metaswarm coco --suite
bbob-constrained`` runs them (COCO's observer on every run, one record per run). The baseline
arm, ``pycma-al``, is pycma's ``cma.ConstrainedFitnessAL`` (augmented Lagrangian; Atamna, Auger,
Hansen 2020) in pycma's recommended ask/tell loop (``fun(x)`` per row, ``es.tell``,
``fun.update(es)``), IPOP-restarted (λ doubled) from the start distribution of
``metaswarm_cmaes.reference.pycma_runtime`` (x0 uniform in the inner 80 % of the box, σ0 = 2,
pycma's ``BoundTransform`` in ``[-5, 5]^d``), on the same problems with the same budget of
``budget-multiplier × d`` f-evaluations (each with one constraint evaluation), stopped when
COCO's final target is hit. Its runs are observed by the same ``bbob-constrained`` observer,
one temporary folder per run, and assembled into COCO's data folder as the suite's are.

Both arms' runtimes come from COCO's own logs (``metaswarm_coco.ecdf.coco_runtimes``); the
figures (``--figures``, default ``OUT/figures``) are ``ecdf-dDD.png``: all functions, then the
nine objectives, one line per arm. ``OUT/coco/`` holds every arm's COCO data for ``cocopp``.
Prints the share of (run, target) pairs each arm reached per dimension and the CPU seconds.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

BASELINE = "pycma-al"


def pycma_al_run(function: int, instance: int, dim: int, budget: int, seed: int) -> dict:
    """One observed run of IPOP pycma with ``cma.ConstrainedFitnessAL``: COCO's files, FEs, CPU s."""
    import cma
    import cocoex

    from metaswarm_coco.constrained import coco_constrained_problem

    cpu0 = time.process_time()
    cocoex.log_level("warning")
    rng = np.random.default_rng(seed)
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="bench-coco-al-") as tmp:
        os.chdir(tmp)
        try:
            suite, problem = coco_constrained_problem(function, instance, dim)
            observer = cocoex.Observer("bbob-constrained", f"result_folder: run algorithm_name: {BASELINE} "
                                                           f"algorithm_info: 'cma.ConstrainedFitnessAL {cma.__version__}'")
            problem.observe_with(observer)
            lower, upper = np.full(dim, -5.0), np.full(dim, 5.0)
            span = upper - lower
            lam = 4 + int(3 * math.log(dim))
            while problem.evaluations < budget and not problem.final_target_hit:
                x0 = lower + 0.1 * span + rng.random(dim) * 0.8 * span
                options = {"popsize": lam, "verbose": -9, "seed": int(rng.integers(1, 2**31 - 1)),
                           "bounds": [lower.tolist(), upper.tolist()], "BoundaryHandler": cma.BoundTransform}
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # pycma's notes (moarchiving absent, flat fitness)
                    fun = cma.ConstrainedFitnessAL(problem, problem.constraint)
                    es = cma.CMAEvolutionStrategy(x0, 0.2 * float(span.mean()), options)
                    while not es.stop() and not problem.final_target_hit:
                        X = es.ask()
                        left = budget - problem.evaluations
                        if left < len(X):  # the budget ends inside this generation
                            for x in X[:left]:
                                problem.constraint(x)
                                problem(x)
                            break
                        es.tell(X, [fun(x) for x in X])
                        fun.update(es)
                lam *= 2
            evaluations, constraint_evaluations = int(problem.evaluations), int(problem.evaluations_constraints)
            problem.free()
            del suite
        finally:
            os.chdir(cwd)
        root = Path(tmp) / "exdata" / "run"
        files = {p.relative_to(root).as_posix(): p.read_text(encoding="utf-8") for p in sorted(root.rglob("*")) if p.is_file()}
    return {"function": function, "instance": instance, "dim": dim, "evaluations": evaluations,
            "constraint_evaluations": constraint_evaluations, "coco_data": files, "cpu_s": time.process_time() - cpu0}


class _Records:
    """The stored COCO files of the baseline's runs, in the shape ``export_coco_data`` reads."""

    def __init__(self, payloads):
        self.payloads = payloads

    def load(self, task):
        return {"metrics": {"coco_data": self.payloads[task.key]["coco_data"]}}


def main(argv=None) -> int:
    from metaswarm.experiments.store import Store, Task

    from metaswarm_coco.command import run_suite
    from metaswarm_coco.constrained import objective_of
    from metaswarm_coco.ecdf import RunRuntimes, coco_runtimes, plot_ecdfs, solved_share
    from metaswarm_coco.report import CONSTRAINED_GROUPS, collect
    from metaswarm_coco.suite import (BBOB_DIMENSIONS, bundled_suites, export_coco_data, load_suite, parse_indices,
                                      plan_suite)
    from importlib import resources

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=Path("results/bench-coco-constrained"))
    p.add_argument("--figures", type=Path, default=None)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--dims", default="2,5,10")
    p.add_argument("--functions", default="1-54")
    p.add_argument("--instances", default="1-2")
    p.add_argument("--budget-multiplier", type=float, default=1000.0)
    p.add_argument("--algorithms", default="cmaes-feasibility,cmaes-epsilon",
                   help="labels of the bundled suite's algorithms to run beside pycma-al")
    p.add_argument("--resume", action="store_true", help="keep the metaswarm arms' sound records in OUT/metaswarm")
    args = p.parse_args(argv)

    path = resources.files("metaswarm_coco").joinpath("experiments", bundled_suites()["bbob-constrained"])
    suite = load_suite(Path(str(path)))
    wanted = [a.strip() for a in args.algorithms.split(",") if a.strip()]
    unknown = [a for a in wanted if a not in suite.labels]
    if unknown:
        print(f"--algorithms: {', '.join(unknown)} not in the suite ({', '.join(suite.labels)})", file=sys.stderr)
        return 2
    suite = dataclasses.replace(
        suite, algorithms=tuple(a for a in suite.algorithms if a[0] in wanted),
        dims=parse_indices(args.dims, "--dims", BBOB_DIMENSIONS), functions=parse_indices(args.functions, "--functions", high=54),
        instances=parse_indices(args.instances, "--instances", high=10_000), budget_multiplier=args.budget_multiplier)
    out = args.out
    figures = args.figures or out / "figures"

    t0 = time.time()
    run_suite(suite, out / "metaswarm", workers=args.workers, resume=args.resume, cocopp=False, progress=False,
              command="python benchmarks/bench_coco_constrained.py " + " ".join(argv if argv is not None else sys.argv[1:]))
    tasks = plan_suite(suite)
    runs, accounting = collect(tasks, Store(out / "metaswarm"))
    cpu = {label: 0.0 for label in suite.labels}
    store = Store(out / "metaswarm")
    for task in tasks:
        cpu[task.algorithm_label] += float(store.load(task).get("cpu_s", 0.0))
    ours_s = time.time() - t0

    t1 = time.time()
    problems = [(f, i, d) for d in suite.dims for f in suite.functions for i in suite.instances]
    jobs = list(zip(*[(f, i, d, suite.budget(d), 7919 * f + 104729 * i + d) for f, i, d in problems]))
    if args.workers == 1:
        payloads = list(map(pycma_al_run, *jobs))
    else:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            payloads = list(pool.map(pycma_al_run, *jobs))
    baseline_tasks, by_key = [], {}
    for k, pl in enumerate(payloads):
        key = f"{BASELINE}-{k}"
        by_key[key] = pl
        baseline_tasks.append(Task("coco", f"f{pl['function']}", BASELINE, 0, 0,
                                   {"problem": {"params": {"function": pl["function"], "instance": pl["instance"],
                                                           "dim": pl["dim"]}}}, key, ""))
        dat = next(t for n, t in pl["coco_data"].items() if n.endswith(".dat"))
        runs.append(RunRuntimes(BASELINE, pl["function"], pl["dim"], pl["instance"], objective_of(pl["function"]),
                                suite.budget(pl["dim"]), coco_runtimes(dat)))
        if pl["evaluations"] > suite.budget(pl["dim"]) or pl["constraint_evaluations"] != pl["evaluations"]:
            print(f"{BASELINE}: f{pl['function']} i{pl['instance']} d{pl['dim']}: {pl['evaluations']} FEs, "
                  f"{pl['constraint_evaluations']} constraint evaluations", file=sys.stderr)
            return 1
    export_coco_data(baseline_tasks, _Records(by_key), out / "coco")
    export_coco_data(tasks, store, out / "coco")
    cpu[BASELINE] = sum(pl["cpu_s"] for pl in payloads)
    baseline_s = time.time() - t1

    arms = [*suite.labels, BASELINE]
    print(f"bbob-constrained: functions {args.functions}, instances {args.instances}, d = {args.dims}, "
          f"budget {args.budget_multiplier:g} x d FEs; {len(problems)} problems per arm")
    print(f"FE accounting (metaswarm arms): metaswarm {accounting['metaswarm_evaluations']}, COCO "
          f"{accounting['coco_evaluations']}, constraint evaluations {accounting.get('coco_constraint_evaluations')}")
    print("share of (run, target) pairs reached within the budget:")
    print("| d | " + " | ".join(arms) + " |")
    print("|---|" + "---|" * len(arms))
    for d in suite.dims:
        print(f"| {d} | " + " | ".join(f"{100 * solved_share([r for r in runs if r.algorithm == a and r.dim == d]):.0f}%"
                                     for a in arms) + " |")
        panels = {"all functions": {a: [r for r in runs if r.algorithm == a and r.dim == d] for a in arms}}
        for g, members in CONSTRAINED_GROUPS.items():
            if any(f in suite.functions for f in members):
                panels[f"{g} (f{members[0]}-f{members[-1]})"] = {
                    a: [r for r in runs if r.algorithm == a and r.dim == d and r.group == g] for a in arms}
        plot_ecdfs(panels, figures / f"ecdf-d{d:02d}.png", title=f"bbob-constrained, d = {d}",
                   max_budget=suite.budget_multiplier)
    print("CPU seconds per arm: " + ", ".join(f"{a} {cpu[a]:.0f}" for a in arms)
          + f"; wall: metaswarm arms {ours_s:.0f} s, {BASELINE} {baseline_s:.0f} s ({args.workers} workers)")
    print(f"figures: {figures}; COCO data: {out / 'coco'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
