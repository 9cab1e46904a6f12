"""The report of a bbob suite run: ``REPORT.md``, ``summary.json``, runtime ECDF figures per
dimension and function group for all algorithms side by side, COCO's data folders and, when
``cocopp`` is installed, its own post-processing (``cocopp/index.html``).

On bbob-constrained the groups are the nine objectives, and the runtimes come from COCO's own
log of each run (its ``.dat`` file, :func:`metaswarm_coco.ecdf.coco_runtimes`): COCO's
precision of a run there is its best ``f − f_opt + Σ max(0, g_j)`` (Dufossé et al. 2022), which
metaswarm's best-so-far history (one row per iteration, ranked by the run's method) does not hold.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.experiments.store import Store, Task, plain
from metaswarm.base.io import write_text_atomic

from .bbob import FUNCTION_GROUPS, function_group
from .constrained import CONSTRAINT_VARIANTS, OBJECTIVES, objective_of
from .ecdf import RunRuntimes, TARGETS, coco_runtimes, plot_ecdfs, runtimes, solved_share
from .suite import CocoSuite, export_coco_data

GROUPS = tuple(FUNCTION_GROUPS)

#: bbob-constrained's groups: its objectives, each with its six functions.
CONSTRAINED_GROUPS = {name: tuple(range(CONSTRAINT_VARIANTS * k + 1, CONSTRAINT_VARIANTS * (k + 1) + 1))
                      for k, name in enumerate(OBJECTIVES)}


def collect(tasks: Sequence[Task], store: Store) -> tuple[list[RunRuntimes], dict[str, Any]]:
    """The runtimes of every run, and the FE accounting totals (metaswarm's and COCO's)."""
    runs = []
    ours = coco = 0
    constraint_evaluations = None
    for task in tasks:
        record = store.load(task)
        r, m = record["result"], record["metrics"]
        p = task.run_spec["problem"]["params"]
        if "coco_constraint_evaluations" in m:
            dat = next(text for name, text in m["coco_data"].items() if name.endswith(".dat"))
            rt, group = coco_runtimes(dat), objective_of(p["function"])
            constraint_evaluations = (constraint_evaluations or 0) + int(m["coco_constraint_evaluations"])
        else:
            best = np.asarray([float(v) for v in r["history_best"]])
            rt = runtimes(np.asarray(r["history_evaluations"]), best, float(m["f_opt"]))
            group = function_group(p["function"])
        runs.append(RunRuntimes(task.algorithm_label, p["function"], p["dim"], p["instance"],
                                group, int(task.run_spec["termination"]["evaluations"]), rt))
        ours += int(r["evaluations"])
        coco += int(m["coco_evaluations"])
    accounting = {"metaswarm_evaluations": ours, "coco_evaluations": coco}
    if constraint_evaluations is not None:
        accounting["coco_constraint_evaluations"] = constraint_evaluations
    return runs, accounting


def _select(runs, **where) -> list[RunRuntimes]:
    return [r for r in runs if all(getattr(r, k) == v for k, v in where.items())]


def run_cocopp(folders: Sequence[Path], out: Path) -> tuple[Path | None, str]:
    """``python -m cocopp -o out FOLDER…`` in a subprocess; returns (index.html or None, a note)."""
    try:
        import importlib.util

        if importlib.util.find_spec("cocopp") is None:
            return None, "cocopp is not installed (pip install 'metaswarm[coco]'); its post-processing was skipped"
    except (ImportError, ValueError):
        return None, "cocopp is not installed; its post-processing was skipped"
    out = out.resolve()
    log = out.parent / "cocopp.log"
    env = dict(os.environ, MPLBACKEND="Agg")
    with open(log, "w", encoding="utf-8") as fh:
        proc = subprocess.run([sys.executable, "-m", "cocopp", "-o", str(out), *(str(Path(f).resolve()) for f in folders)],
                              stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env, cwd=out.parent,
                              check=False)
    index = out / "index.html"
    if proc.returncode != 0 or not index.exists():
        return None, f"cocopp failed (exit code {proc.returncode}); see {log.name}"
    return index, f"cocopp's own post-processing: {index.relative_to(out.parent).as_posix()} (log: {log.name})"


def write_coco_report(suite: CocoSuite, tasks: Sequence[Task], store: Store, out: Path, *,
                      invocation: dict[str, Any], cocopp: bool = True) -> Path:
    """Write the report into ``out`` and return the path of ``REPORT.md``."""
    runs, accounting = collect(tasks, store)
    folders = export_coco_data(tasks, store, out / "coco")
    labels = suite.labels
    figures = out / "figures"
    group_members = CONSTRAINED_GROUPS if suite.constrained else FUNCTION_GROUPS
    groups = tuple(group_members)
    lines = [f"# {suite.title}", ""]
    if suite.description:
        lines += [suite.description.strip(), ""]
    lines += [
        f"COCO {suite.suite} suite: algorithms {', '.join(labels)}; dimensions {', '.join(map(str, suite.dims))}; "
        f"functions {_ranges(suite.functions)}; instances {_ranges(suite.instances)} (one run each); "
        f"budget {suite.budget_multiplier:g} × d FEs; a run stops at f_opt + {suite.precision:g}.",
        "",
        f"Runs: {len(tasks)} ({invocation.get('executed', 0)} executed, {invocation.get('reused', 0)} reused"
        + (f", on {invocation['executor']}" if invocation.get("executor") else "") + ").",
        "",
        f"FE accounting: metaswarm counted {accounting['metaswarm_evaluations']} FEs, COCO's observer "
        f"{accounting['coco_evaluations']} "
        + ("(equal)." if accounting["metaswarm_evaluations"] == accounting["coco_evaluations"] else "(DIFFERENT)."),
        "",
    ]
    if "coco_constraint_evaluations" in accounting:
        n = accounting["coco_constraint_evaluations"]
        lines += [f"Constraint evaluations (COCO's count): {n} "
                  + ("(one per FE)." if n == accounting["metaswarm_evaluations"] else "(DIFFERENT from the FEs)."), "",
                  "Methods: " + "; ".join(f"{label}: {suite.handling_of(label).get('constraint_handling', 'feasibility')}"
                                          + (f" {suite.handling_of(label)['constraint_params']}"
                                             if suite.handling_of(label).get("constraint_params") else "")
                                          for label in labels) + ".", "",
                  "Runtimes are read from COCO's log of each run: its precision is the best f − f_opt + Σ max(0, g_j) "
                  "(Dufossé et al. 2022); x counts FEs (cocopp's x adds the constraint evaluations, twice these).", ""]
    lines += [
        "## Share of (run, target) pairs reached within the budget",
        "",
        f"{len(TARGETS)} targets f_opt + 10^k, k from 2 down to -8; the last value of each ECDF below.",
        "",
    ]
    summary: dict[str, Any] = {"title": suite.title, "algorithms": labels, "dims": list(suite.dims),
                               "functions": list(suite.functions), "instances": list(suite.instances),
                               "budget_multiplier": suite.budget_multiplier, "accounting": accounting,
                               "solved_share": {}, "final_target_runs": {}}
    headers = ["d", "algorithm", "all", *groups]
    rows = []
    for d in suite.dims:
        for label in labels:
            mine = _select(runs, algorithm=label, dim=d)
            shares = [solved_share(mine)] + [solved_share([r for r in mine if r.group == g]) for g in groups]
            rows.append([str(d), label, *(_pct(s) for s in shares)])
            summary["solved_share"].setdefault(str(d), {})[label] = dict(zip(["all", *groups], shares))
            summary["final_target_runs"].setdefault(str(d), {})[label] = int(sum(np.isfinite(r.runtimes[-1]) for r in mine))
    lines += _table(headers, rows) + [""]
    lines += ["## Runs that reached the final target f_opt + 1e-8", "",
              *_table(["algorithm", *(f"d = {d}" for d in suite.dims)],
                      [[label, *(f"{summary['final_target_runs'][str(d)][label]}/{len(_select(runs, algorithm=label, dim=d))}"
                                 for d in suite.dims)] for label in labels]), ""]
    lines += ["## Runtime ECDFs", "",
              ("Per dimension: all functions, then the nine objectives (six numbers of constraints each); "
               if suite.constrained else "Per dimension: all functions, then the five bbob function groups; ")
              + "one line per algorithm. "
              "x: FEs / d (log); y: share of (run, target) pairs reached.", ""]
    for d in suite.dims:
        panels = {"all functions": {a: _select(runs, algorithm=a, dim=d) for a in labels}}
        for g in groups:
            members = [f for f in group_members[g] if f in suite.functions]
            if members:
                panels[f"{g} (f{members[0]}-f{members[-1]})" if len(members) > 1 else f"{g} (f{members[0]})"] = {
                    a: [r for r in _select(runs, algorithm=a, dim=d) if r.group == g] for a in labels}
        path = plot_ecdfs(panels, figures / f"ecdf-d{d:02d}.png", title=f"{suite.suite}, d = {d}",
                          max_budget=suite.budget_multiplier)
        lines += [f"### d = {d}", "", f"![runtime ECDFs, d = {d}]({path.relative_to(out).as_posix()})", ""]
    lines += ["## COCO data", "",
              f"COCO's own data format, one folder per algorithm (written by cocoex's {suite.suite} observer during each run):",
              "", *(f"- `{p.relative_to(out).as_posix()}/`" for p in folders.values()), "",
              "Post-process them with `python -m cocopp " + " ".join(p.relative_to(out).as_posix() for p in folders.values())
              + "` (run in this folder).", ""]
    if cocopp:
        _, note = run_cocopp(list(folders.values()), out / "cocopp")
        lines += [f"Post-processing: {note}.", ""]
    if invocation.get("command"):
        lines += ["## Reproduce", "", f"    {invocation['command']}", ""]
    write_text_atomic(out / "summary.json", json.dumps(plain(summary), indent=1, allow_nan=False))
    report = out / "REPORT.md"
    write_text_atomic(report, "\n".join(lines))
    return report


def _pct(v: float) -> str:
    return "–" if not np.isfinite(v) else f"{100 * v:.0f}%"


def _ranges(values: Sequence[int]) -> str:
    out, start, prev = [], None, None
    for v in values:
        if start is None:
            start = prev = v
        elif v == prev + 1:
            prev = v
        else:
            out.append(f"{start}-{prev}" if prev != start else str(start))
            start = prev = v
    if start is not None:
        out.append(f"{start}-{prev}" if prev != start else str(start))
    return ",".join(out)


def _table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|",
            *("| " + " | ".join(r) + " |" for r in rows)]
