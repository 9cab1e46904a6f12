"""Parallel evaluation inside one run: wall time of a run with ``workers=N`` against serial.

    python benchmarks/bench_parallel.py                 # 5 ms per point, workers 2 and 4
    python benchmarks/bench_parallel.py --delay 0.001 --workers 2 4 8

The objective stands for an external simulator: it waits ``delay`` seconds per point (so the
figure does not depend on how many idle cores the machine has) and returns the sphere cost.
Each round runs PSO (Np = 40, 10 iterations, 440 evaluations) serially and with each
``workers`` value, in rotating order; the table shows median wall times (including the start of
the worker processes), the speed-up over serial, and checks that every run's Result equals the
serial one.

Target: with 5 ms per point, ``workers=4`` at least 2 times faster than serial. At 1 ms per
point the start of the pool eats the gain of such a short run: parallel evaluation is for
objectives that take milliseconds or more per point.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

import metaswarm as ms

class SlowSphere:
    """The sphere, ``delay`` seconds per point (the delay travels with the object to the workers)."""

    __name__ = "slow_sphere"

    def __init__(self, delay: float):
        self.delay = delay

    def __call__(self, X):
        time.sleep(self.delay * X.shape[0])
        return np.sum(X ** 2, axis=1)


def run(function, workers):
    return ms.minimize(function, [(-5, 5)] * 8, algorithm="pso", vectorized=True, iterations=10, seed=1,
                       population_size=40, workers=workers)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--delay", type=float, default=0.005)
    parser.add_argument("--workers", type=int, nargs="+", default=[2, 4])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    function = SlowSphere(args.delay)
    configs = [None] + args.workers
    times = {c: [] for c in configs}
    reference = None
    same = True
    for r in range(args.rounds):
        for c in configs[r % len(configs):] + configs[: r % len(configs)]:
            t0 = time.perf_counter()
            result = run(function, c)
            times[c].append(time.perf_counter() - t0)
            if c is None:
                reference = result if reference is None else reference
            elif reference is not None:
                same &= result == reference
    serial = statistics.median(times[None])
    print(f"{'workers':<10} {'median s':>9} {'speed-up':>9}")
    for c in configs:
        median = statistics.median(times[c])
        print(f"{'serial' if c is None else c:<10} {median:>9.3f} {serial / median:>9.2f}")
    print("results equal to serial:", same)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
