"""Start-up time of the command line: ``metaswarm list``, ``--help`` and ``describe``.

    python benchmarks/bench_startup.py             # 9 interleaved rounds
    python benchmarks/bench_startup.py --rounds 15

Each round starts a fresh interpreter for every command, in rotating order, and measures its
wall time. Beside the absolute medians the table shows the ratio to the floor every metaswarm
command pays, ``import numpy, pluggy; from pydantic import BaseModel`` (the core's three dependencies),
measured in the same rounds: on a loaded machine both grow, the ratio much less. The table's
first line says whether Python caches bytecode (``PYTHONDONTWRITEBYTECODE`` unset): without the
cache every metaswarm module is compiled from source at each start, the floor's modules (installed
with their bytecode) are not, and the ratios are higher than an installed package's. The CPU time
(user + system) of each interpreter is shown too: waiting for a core on a busy machine adds
to the wall time, not to it, so its ratio is the steadier of the two. The row
``import metaswarm`` is the package alone, which every command imports first: the commands'
own share is their distance to it (plugins are listed from their manifests and imported only
when used, :mod:`metaswarm.registry.manifest`). The run also checks that none of the heavy
optional modules (scipy, matplotlib, tqdm, distributed, PIL) is imported by these commands, nor
the engine (``describe`` imports the plugin's parameter models, not its builders:
:class:`~metaswarm.registry.entries.DeferredBuild`).

Targets: ``list`` and ``--help`` under 0.5 s on an idle machine; ``list``, ``--help`` and
``describe`` at most 1.6 times the floor.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

HEAVY = ("scipy", "matplotlib", "tqdm", "distributed", "dask", "PIL")
#: The engine's modules, which none of these commands needs.
ENGINE = ("metaswarm.core.engine", "metaswarm.core.optimizer", "metaswarm.core.checkpoint")

COMMANDS = {
    "floor (numpy, pydantic models, pluggy)": ["-c", "import numpy, pluggy; from pydantic import BaseModel, Field"],
    "import metaswarm (the facade)": ["-c", "import metaswarm"],
    "metaswarm list": ["-m", "metaswarm", "list"],
    "metaswarm --help": ["-m", "metaswarm", "--help"],
    "metaswarm describe pppio": ["-m", "metaswarm", "describe", "pppio"],
}

PROBE = """
import contextlib, io, json, sys
from metaswarm.cli.main import main
with contextlib.redirect_stdout(io.StringIO()):
    main(sys.argv[1:])
print(json.dumps(sorted({m.split('.')[0] for m in sys.modules} & set(%r)) + sorted(set(sys.modules) & set(%r))))
""" % (HEAVY, ENGINE)


def heavy_modules(argv: list[str]) -> list[str]:
    """The heavy modules and the engine's modules a command imports (run in a fresh interpreter)."""
    out = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=9)
    args = parser.parse_args()
    names = list(COMMANDS)
    times: dict[str, list[float]] = {name: [] for name in names}
    cpu: dict[str, list[float]] = {name: [] for name in names}
    for r in range(args.rounds):
        for name in names[r % len(names):] + names[: r % len(names)]:
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, *COMMANDS[name]], stdout=subprocess.DEVNULL, check=True)
            times[name].append(time.perf_counter() - t0)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu[name].append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    floor, cpu_floor = statistics.median(times[names[0]]), statistics.median(cpu[names[0]])
    cached = not os.environ.get("PYTHONDONTWRITEBYTECODE")
    print(f"bytecode cache: {'on' if cached else 'off (PYTHONDONTWRITEBYTECODE is set)'}; {args.rounds} rounds")
    print(f"{'command':<40} {'median s':>9} {'x floor':>8} {'CPU s':>7} {'x floor':>8}")
    for name in names:
        median, cpu_median = statistics.median(times[name]), statistics.median(cpu[name])
        print(f"{name:<40} {median:>9.3f} {median / floor:>8.2f} {cpu_median:>7.3f} {cpu_median / cpu_floor:>8.2f}")
    print()
    ok = True
    for argv in (["list"], ["--help"], ["describe", "pppio"]):
        heavy = heavy_modules(argv)
        ok &= not heavy
        print(f"metaswarm {' '.join(argv):<20} imports {', '.join(heavy) if heavy else 'none of ' + ', '.join(HEAVY)}"
              f"{'' if heavy else ', nor the engine'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
