"""Cost of a run under each executor, and throughput of many tiny runs through the store.

    python benchmarks/bench_executors.py            # 3 rounds
    python benchmarks/bench_executors.py --quick    # 2 rounds, fewer runs

*Executors.* The same PPPIO runs (``ucav-case1``, Np = 150, 60 iterations, distinct seeds) on
a local process pool and on a Dask ``LocalCluster`` of the same number of workers, as
``metaswarm experiment --dask local`` starts it (without ``MALLOC_TRIM_THRESHOLD_``), and on a
``LocalCluster`` with the nanny's default ``MALLOC_TRIM_THRESHOLD_=65536`` (how it was started
before). The figure is the CPU time per run measured in the worker (``cpu_s`` of the record:
``time.process_time`` around the run), median over runs, and its ratio to the pool's.
Target: Dask ≤ 1.1× the pool.

*Tiny runs.* Runs of 20 evaluations (sphere, d = 2, random search) in this process, each
written as a record through :class:`~metaswarm.experiments.Store`: with an fsync per record
(``sync_interval=0``, how records were written before) and with the batched flush (the
default). The figure is runs per second of wall time, median over rounds.

Rounds alternate the arms, so machine load falls on all of them alike.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import textwrap
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from metaswarm.experiments import Store, parse_section, plan  # noqa: E402
from metaswarm.experiments import runner  # noqa: E402
from metaswarm.experiments.spec import ExperimentSpec  # noqa: E402
import tomllib  # noqa: E402


def tasks_of(toml: str, runs: int):
    section = parse_section(tomllib.loads(textwrap.dedent(toml)), name="bench", where="bench")
    return plan(ExperimentSpec("bench", "bench", "", (section,), "bench"), runs=runs)


PPPIO = """
seed = 5
[termination]
iterations = 60
[[problems]]
name = "ucav-case1"
[[algorithms]]
name = "pppio"
population_size = 150
"""

TINY = """
seed = 1
[termination]
evaluations = 20
[[problems]]
name = "sphere"
dim = 2
[[algorithms]]
name = "random_search"
population_size = 10
"""


def cpu_per_run(make_executor, tasks) -> float:
    executor = make_executor()
    try:
        list(executor.map_unordered(runner._safe_execute, tasks[:executor.workers]))  # warm the workers
        payloads = list(executor.map_unordered(runner._safe_execute, tasks))
    finally:
        executor.close()
    errors = [p["error"] for p in payloads if "error" in p]
    if errors:
        raise SystemExit(errors[0])
    return statistics.median(p["cpu_s"] for p in payloads)


def dask_local(workers: int, nanny_default: bool):
    def make():
        saved = runner.DASK_UNSET_ENV, runner.DASK_LOCAL_CONFIG
        if nanny_default:
            runner.DASK_UNSET_ENV, runner.DASK_LOCAL_CONFIG = (), {}
        try:
            return runner.DaskExecutor("local", workers)
        finally:
            runner.DASK_UNSET_ENV, runner.DASK_LOCAL_CONFIG = saved
    return make


def tiny_runs_per_second(tasks, sync_interval: float) -> float:
    with tempfile.TemporaryDirectory(dir=os.environ.get("BENCH_DIR")) as out:
        store = Store(Path(out), sync_interval=sync_interval)
        t0 = time.perf_counter()
        for task in tasks:
            store.write(task, runner.execute_run(task))
        store.sync()
        return len(tasks) / (time.perf_counter() - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rounds", type=int)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    rounds = args.rounds or (2 if args.quick else 3)
    n_runs = 4 * args.workers if args.quick else 8 * args.workers

    heavy = tasks_of(PPPIO, n_runs)
    arms = {
        "process pool": lambda: runner.ProcessExecutor(args.workers),
        "Dask LocalCluster": dask_local(args.workers, nanny_default=False),
        "Dask LocalCluster, Dask defaults": dask_local(args.workers, nanny_default=True),
    }
    cpu = {name: [] for name in arms}
    for r in range(rounds):
        order = list(arms)[r % len(arms):] + list(arms)[:r % len(arms)]
        for name in order:
            cpu[name].append(cpu_per_run(arms[name], heavy))
        print(f"round {r + 1}/{rounds}: " + ", ".join(f"{k} {v[-1]:.3f} s" for k, v in cpu.items()), file=sys.stderr)
    pool = statistics.median(cpu["process pool"])
    print(f"\nCPU per PPPIO run (ucav-case1, Np 150, 60 iterations; {n_runs} runs x {rounds} rounds, "
          f"{args.workers} workers)")
    print(f"{'executor':<44} {'CPU s/run':>10} {'x pool':>8}")
    for name, values in cpu.items():
        m = statistics.median(values)
        print(f"{name:<44} {m:>10.3f} {m / pool:>8.2f}")

    tiny = tasks_of(TINY, 300 if args.quick else 1000)
    rate = {"fsync per record": [], "batched flush (default)": []}
    for r in range(rounds):
        for name in (list(rate) if r % 2 == 0 else list(rate)[::-1]):
            rate[name].append(tiny_runs_per_second(tiny, 0 if name.startswith("fsync") else 1.0))
    before = statistics.median(rate["fsync per record"])
    print(f"\nTiny runs through the store ({len(tiny)} runs of 20 FEs, in this process, {rounds} rounds)")
    print(f"{'records':<44} {'runs/s':>10} {'x before':>8}")
    for name, values in rate.items():
        m = statistics.median(values)
        print(f"{name:<44} {m:>10.0f} {m / before:>8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
