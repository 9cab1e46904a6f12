"""Open against closed loop, paired: the same take-off plan flown to the end and replanned.

    python -m metaswarm_ucav.flight.paired --case 1 --algorithm pppio --seeds 0 1 2 3 4 5 6 7
           [--budget 5000] [--initial-budget 30000] [--check-every 2] [--replan-every 10]
           [--encoding cartesian|spherical] [--zone-margin 0]

For each seed one closed-loop flight is flown in the case's bundled truth; its take-off plan is
the open loop's (the take-off plan depends only on the flight's seed), so the open-loop flight is
that plan flown to the end (:func:`open_loop_of`, no second planning). Prints one JSON object
per seed (``time_inside``, ``under_length``, ``min_clearance``, ``feasible``, replans and
rejected replans, open and closed) and the Wilcoxon signed-rank test of the paired
``time_inside`` (two-sided, scipy's ``wilcoxon``, zero differences dropped as ``"wilcox"``).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from .measure import flight_metrics
from .params import FlightParams
from .routes import _flown_fillets, _flown_route, _track
from .simulate import Flight


def open_loop_of(flight: Flight) -> Flight:
    """The flight of the take-off plan of ``flight`` flown to the end (the open loop)."""
    plan = flight.plans[0]
    speed = flight.scenario.ucav.speed
    arrived = plan.smoothed.length / speed
    params = flight.params.model_copy(update={"replan_every": None})
    times, points, plan_of = _track([plan], [0.0], arrived, speed, params.measure_step)
    route, sagitta = _flown_route([plan], [0.0], arrived, speed)
    return Flight(flight.scenario, flight.truth, flight.world, params, flight.algorithm, flight.seed, [plan],
                  times, points, plan_of, _flown_fillets([plan], [0.0], arrived, speed), [plan], route, sagitta)


KEYS = ("time_inside", "under_length", "min_clearance", "feasible", "replans", "rejected")


def main(argv=None) -> int:
    from scipy import stats

    from metaswarm.tools.config import algorithm_spec

    from .. import bundled_scenario
    from .run_kind import bundled_truth
    from .simulate import fly

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", type=int, choices=(1, 2, 3), required=True)
    ap.add_argument("--algorithm", required=True)
    ap.add_argument("--population", type=int, default=30)
    ap.add_argument("--seeds", type=int, nargs="+", required=True)
    ap.add_argument("--budget", type=int, default=5000)
    ap.add_argument("--initial-budget", type=int, default=30000)
    ap.add_argument("--check-every", type=float, default=2.0)
    ap.add_argument("--replan-every", type=float, default=10.0)
    ap.add_argument("--encoding", choices=("cartesian", "spherical"), default="cartesian")
    ap.add_argument("--zone-margin", type=float, default=0.0)
    args = ap.parse_args(argv)
    scenario = bundled_scenario(f"case{args.case}")
    truth = bundled_truth(f"case{args.case}-turn-popup")
    algorithm = algorithm_spec({"name": args.algorithm, "population_size": args.population})
    params = FlightParams(budget=args.budget, initial_budget=args.initial_budget, check_every=args.check_every,
                          replan_every=args.replan_every, encoding=args.encoding, zone_margin=args.zone_margin)
    open_inside, closed_inside = [], []
    for seed in args.seeds:
        closed = fly(scenario, truth, algorithm, params, seed)
        mc, mo = flight_metrics(closed), flight_metrics(open_loop_of(closed))
        open_inside.append(mo["time_inside"])
        closed_inside.append(mc["time_inside"])
        print(json.dumps({"case": args.case, "algorithm": args.algorithm, "seed": seed, **_options(args),
                          "open": {k: mo[k] for k in KEYS}, "closed": {k: mc[k] for k in KEYS}}), flush=True)
    a, b = np.asarray(open_inside), np.asarray(closed_inside)
    p = float(stats.wilcoxon(a, b, zero_method="wilcox").pvalue) if np.any(a != b) else float("nan")
    print(json.dumps({"case": args.case, "algorithm": args.algorithm, **_options(args), "pairs": len(a),
                      "open_mean": float(a.mean()), "closed_mean": float(b.mean()),
                      "margin_mean": float((a - b).mean()), "margin_median": float(np.median(a - b)),
                      "closed_lower": int((b < a).sum()), "equal": int((b == a).sum()), "signed_rank_p": p}))
    return 0


def _options(args) -> dict:
    """The encoding and the zone margin, when they are not the defaults (the lines stay as before)."""
    out = {}
    if args.encoding != "cartesian":
        out["encoding"] = args.encoding
    if args.zone_margin != 0:
        out["zone_margin"] = args.zone_margin
    return out


if __name__ == "__main__":
    raise SystemExit(main())
