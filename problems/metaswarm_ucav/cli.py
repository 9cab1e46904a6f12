"""``metaswarm evaluate``: the cost terms of one path on a UCAV problem.

    metaswarm evaluate --problem ucav-case1 --path FILE.json [--sample-step S] [--json]

``FILE.json`` holds ``{"waypoints": [[x, y, z], …]}`` (S first, T last) or ``{"x": […]}`` (a
decision vector of ``2D`` numbers). Other keys are ignored, so the ``path.json`` written by
``metaswarm run --out`` can be evaluated again.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from metaswarm.registry.entries import Command
from metaswarm.base.errors import ConfigError

from .cost import TERM_KEYS, as_polylines, evaluate_polylines
from .problem import UcavProblem


def positive_step(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text} is invalid: must be a finite number > 0")
    return value


def _configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problem", required=True, metavar="NAME",
                   help="a UCAV problem: ucav-case1, ucav-case2, ucav-case3, or ucav with --problem-set scenario=FILE")
    p.add_argument("--problem-set", action="append", metavar="K=V",
                   help="problem parameter, e.g. scenario=my.toml or waypoints=12 (repeatable)")
    p.add_argument("--path", required=True, type=Path, metavar="FILE.json",
                   help='{"waypoints": [[x, y, z], ...]} (S first, T last) or {"x": [...]} (decision vector)')
    p.add_argument("--sample-step", type=positive_step, metavar="S",
                   help="step of the collision sampling (default: the problem's, 0.5)")
    p.add_argument("--json", action="store_true", help="print one JSON object of all terms")


def path_from_mapping(problem: UcavProblem, data: dict, source: str) -> np.ndarray:
    """The polyline ``(p, 3)`` a path file describes (see the module docstring)."""
    if "waypoints" in data:
        try:
            W = as_polylines(problem.scenario, data["waypoints"])
        except ConfigError as exc:
            raise ConfigError(f"{source}: {exc}") from None
        if W.shape[0] != 1:
            raise ConfigError(f"{source}: waypoints: expected one path (a list of [x, y, z] points), got {W.shape[0]} paths")
        return W[0]
    if "x" in data:
        return problem.decode(decision_vector(problem, data["x"], source)).waypoints
    raise ConfigError(
        f"{source}: expected a key 'waypoints' ([[x, y, z], ...], S first, T last) or 'x' "
        f"(a decision vector of {problem.dimension} numbers)"
    )


def decision_vector(problem: UcavProblem, values, source: str) -> np.ndarray:
    """Check a decision vector: ``2D`` finite numbers within the bounds."""
    d = problem.dimension
    if not isinstance(values, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise ConfigError(f"{source}: 'x' must be a list of {d} numbers")
    x = np.asarray(values, dtype=float)
    if x.shape != (d,):
        raise ConfigError(f"{source}: 'x' has {x.size} numbers, expected {d} (2D with D = {problem.waypoint_count})")
    if not np.all(np.isfinite(x)):
        raise ConfigError(f"{source}: 'x' must hold finite numbers")
    slack = 1e-9 * (problem.upper - problem.lower)
    bad = np.flatnonzero((x < problem.lower - slack) | (x > problem.upper + slack))
    if bad.size:
        i = int(bad[0])
        raise ConfigError(f"{source}: x[{i}] = {x[i]:g} is outside the bounds [{problem.lower[i]:g}, {problem.upper[i]:g}]")
    return x


def format_table(problem: UcavProblem, terms: dict, step: float, source: str, points: int) -> str:
    """The readable output of ``evaluate``."""
    P = problem.scenario.penalty
    rows = [
        ("C_length", terms["length"], "1 − L_ST/L_traj"),
        ("C_altitude", terms["altitude"], "(A_traj − Z_min)/(Z_max − Z_min)"),
        ("C_danger", terms["danger"], "min(1, L_inside/Σ 2r)"),
        ("C_power", terms["power"], f"0 or P + L_nf/L_traj (P = {P:g})"),
        ("C_collision", terms["collision"], "0 or P + L_under/L_traj"),
        ("C_smoothing", terms["smoothing"], "0 or P + N_impossible/N_total"),
        ("F (total)", terms["total"], ""),
    ]
    z_min, z_max = problem.scenario.z_limits
    quantities = [
        ("L_traj", terms["L_traj"], f"max_length {problem.scenario.max_length:.6g}"),
        ("L_ST", terms["L_ST"], ""),
        ("A_traj", terms["A_traj"], f"Z_min {z_min:.6g}, Z_max {z_max:.6g}"),
        ("L_inside", terms["L_inside"], ""),
        ("L_under", terms["L_under"], f"certified (U12); base sample step {step:g}"),
        ("L_under_error", terms["L_under_error"], "bound of the error of L_under"),
        ("L_nf", terms["L_nf"], ""),
        ("N_impossible", terms["N_impossible"], f"of N_total {terms['N_total']}"),
    ]
    lines = [f"{problem.name}: path {source} ({points} points, {points - 2} interior), sample step {step:g}", ""]
    for name, value, note in rows + [("", None, "")] + quantities:
        if value is None:
            lines.append("")
            continue
        shown = f"{value}" if isinstance(value, int) else f"{value:.6f}"
        lines.append(f"  {name:<13}{shown:>14}   {note}".rstrip())
    tol = problem.scenario.terrain.clearance_tolerance
    lines += ["", f"  feasible     {'yes' if terms['feasible'] else 'no'}   certified: the same at any sample step "
                  f"(dips under {tol:g} count as touching, U12)"]
    return "\n".join(lines)


def json_number(value):
    """``value`` for JSON: a non-finite float becomes ``null`` (JSON has no NaN)."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _run(args: argparse.Namespace) -> int:
    from metaswarm.tools.config import parse_assignment
    from metaswarm.base.io import read_mapping
    from metaswarm.registry import get_registry

    params = dict(parse_assignment(item) for item in args.problem_set or ())
    problem = get_registry().make_problem(args.problem, **params)
    if not isinstance(problem, UcavProblem):
        raise ConfigError(f"evaluate: problem '{args.problem}' is not a UCAV problem (use ucav-case1, ucav-case2, ucav-case3 or ucav)")
    step = problem.sample_step if args.sample_step is None else args.sample_step
    W = path_from_mapping(problem, read_mapping(args.path), str(args.path))
    from metaswarm.tools.sizing import sample_work

    length = float(np.sum(np.linalg.norm(np.diff(W, axis=0), axis=1)))
    sample_work(step, "--sample-step" if args.sample_step is not None else "sample_step", length=length,
                what="the collision samples of the path")  # sized before the path is sampled
    terms = evaluate_polylines(problem.scenario, W, step).row(0)
    if args.json:
        print(json.dumps({k: json_number(terms[k]) for k in TERM_KEYS}, allow_nan=False))
    else:
        print(format_table(problem, terms, step, str(args.path), W.shape[0]))
    return 0


EVALUATE = Command(
    "evaluate", "cost terms of one path on a UCAV problem", _configure, _run,
    "Evaluate one path on a UCAV problem and print every term of the cost, Eq. (2). Examples:\n"
    "  metaswarm evaluate --problem ucav-case1 --path path.json\n"
    "  metaswarm evaluate --problem ucav --problem-set scenario=my.toml --path path.json --json\n"
    'The path file holds {"waypoints": [[x, y, z], ...]} (S first, T last) or {"x": [...]}.',
)
