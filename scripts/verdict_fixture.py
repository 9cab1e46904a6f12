"""Write the stored-paths fixture of the certified verdict (``tests/ucav/data/reproduce_best_paths.json``).

    python scripts/verdict_fixture.py RESULTS_DIR [--out tests/ucav/data/reproduce_best_paths.json]

``RESULTS_DIR`` is the output of ``metaswarm reproduce [--full]``. The fixture holds the best
solution of every cell of every UCAV section (from ``summary.json``'s ``best_run_record``), with
its problem, the run's best cost and the verdict its record carries. ``tests/ucav/test_ucav_certified.py``
checks that the search, ``evaluate`` at steps 0.5, 0.1 and 0.01, the solution metrics and
``path.json`` all give that verdict.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def best_paths(results: Path) -> list[dict]:
    summary = json.loads((results / "summary.json").read_text(encoding="utf-8"))
    paths, seen = [], set()
    for section in summary["sections"]:
        for group in section["groups"]:
            for row in group["rows"]:
                record_path = row.get("best_run_record")
                if not record_path or record_path in seen:
                    continue
                seen.add(record_path)
                record = json.loads((results / record_path).read_text(encoding="utf-8"))
                problem = record["run_spec"]["problem"]
                metrics = record.get("metrics") or {}
                if not problem["name"].startswith("ucav") or "feasible" not in metrics:
                    continue
                paths.append({
                    "label": f"{section['name']} / {group['name']} / {row['row']} (seed {record['task']['seed']})",
                    "problem": problem["name"], "params": problem.get("params", {}),
                    "x": record["result"]["best_x"], "cost": float(record["result"]["best_cost"]),
                    "feasible": metrics["feasible"], "feasible_recheck": metrics.get("feasible_recheck"),
                })
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="output directory of metaswarm reproduce")
    parser.add_argument("--out", type=Path, default=Path("tests/ucav/data/reproduce_best_paths.json"))
    args = parser.parse_args(argv)
    paths = best_paths(args.results)
    command = json.loads((args.results / "summary.json").read_text())["invocation"].get("command", "metaswarm reproduce")
    data = {"description": f"Best solution of every UCAV cell of `{command.split(' --out')[0]}`, with the run's best "
                           f"cost and its certified verdict (U12).", "paths": paths}
    args.out.write_text(json.dumps(data, indent=None) + "\n", encoding="utf-8")
    print(f"{len(paths)} paths ({sum(p['feasible'] for p in paths)} feasible) written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
