"""The experiment run kind ``flight``: a run is one flight, open or closed loop.

In an experiment section::

    [run]
    kind = "flight"
    budget = 5000                 # any FlightParams field, and truth
    truth = "case1-turn-popup"    # a bundled truth, or a truth file (TOML/JSON)
    uavs = 3                      # a team (flight/team.py); default 1

    [[algorithms]]
    name = "pppio"
    label = "PPPIO open"
    run = { replan_every = "none" }   # the open loop

The run's :class:`~metaswarm.Result` holds the flight: ``best_cost`` is ``true_cost`` (Eq. 2 of
the flown track against the true world), ``best_x`` the take-off plan (:func:`take_off_x`), ``evaluations`` the FEs
of all plans, ``iterations`` the number of plans, and the history one entry per plan (its time
as the iteration, cumulative FEs, its predicted cost). The metrics are
:func:`~.measure.flight_metrics`; ``[reports] measure = "time_inside"`` compares one of them.
"""

from __future__ import annotations

import time
from importlib import resources
from pathlib import Path

import numpy as np
from pydantic import field_validator

from metaswarm import ConfigError, Result, RunKind

from ..truth import Truth, load_truth
from .measure import flight_metrics
from .params import FlightParams
from .simulate import fly

BUNDLED_TRUTHS = ("case1-turn-popup", "case2-turn-popup", "case3-turn-popup")


def bundled_truth(name: str) -> Truth:
    """A truth shipped in ``truths/``."""
    if name not in BUNDLED_TRUTHS:
        raise ConfigError(f"unknown bundled truth '{name}'; known: {', '.join(BUNDLED_TRUTHS)}")
    with resources.as_file(resources.files("metaswarm_ucav") / "truths" / f"{name}.toml") as path:
        return load_truth(path)


def resolve_truth(value: str | None, scenario) -> Truth | None:
    """``value`` is a bundled truth's name or a file; ``None``: the scenario's own ``truth``."""
    if value is None:
        return scenario.truth
    if value in BUNDLED_TRUTHS:
        return bundled_truth(value)
    path = Path(value)
    if not path.is_file():
        raise ConfigError(f"truth '{value}': neither a bundled truth ({', '.join(BUNDLED_TRUTHS)}) nor a file")
    return load_truth(path)


class FlightRunParams(FlightParams):
    """:class:`FlightParams` and the truth of the world flown in."""

    truth: str | None = None

    @field_validator("replan_every", mode="before")
    @classmethod
    def _open_loop(cls, value):
        return None if isinstance(value, str) and value.lower() in ("none", "open") else value


def execute_flight(spec, params: FlightRunParams, problem, registry):
    """One flight for an experiment (see the module docstring)."""
    from ..problem import UcavProblem

    if not isinstance(problem, UcavProblem):
        raise ConfigError(f"run kind 'flight': problem '{problem.name}' is not a UCAV problem")
    if any(v is not None for v in spec.termination.model_dump().values()):
        raise ConfigError("run kind 'flight': the budget is set per plan ([run] budget / budget_ms), not by [termination]")
    scenario = problem.scenario
    truth = resolve_truth(params.truth, scenario)
    flight_params = FlightParams(**params.model_dump(exclude={"truth"}))
    seed = spec.seed if spec.seed is not None else 0
    t0 = time.perf_counter()
    if flight_params.uavs > 1:
        return _execute_team(spec, problem, scenario, truth, flight_params, seed, registry, t0)
    flight = fly(scenario, truth, spec.algorithm, flight_params, seed, registry)
    elapsed = time.perf_counter() - t0
    metrics = flight_metrics(flight)
    plans = flight.attempts
    result = _flight_result(spec, problem, take_off_x(problem, flight_params, plans[0]), plans, metrics, elapsed)
    metrics["truth"] = flight.truth.name
    metrics["plan_times"] = [p.time for p in plans]
    metrics["plan_reasons"] = [p.reason for p in plans]
    metrics["plan_adopted"] = [p.adopted for p in plans]
    return result, metrics


def _execute_team(spec, problem, scenario, truth, flight_params, seed, registry, t0):
    """A team's run: the metrics of the module docstring summed over the UCAVs (``time_inside``,
    ``length_inside``, ``under_length``, ``evaluations``, ``plans``, ``replans``, ``rejected``),
    the worst of them (``min_clearance``, ``feasible`` of all), the separation kept, and ``uavs``:
    each UCAV's own."""
    from .team import fly_team, team_metrics

    team = fly_team(scenario, truth, spec.algorithm, flight_params, seed, registry)
    elapsed = time.perf_counter() - t0
    tm = team_metrics(team)
    per = tm["uavs"]
    metrics = {k: float(sum(m[k] for m in per)) for k in ("time_inside", "length_inside", "under_length", "true_cost")}
    metrics.update({k: int(sum(m[k] for m in per)) for k in ("evaluations", "plans", "replans", "rejected")})
    metrics["min_clearance"] = min(m["min_clearance"] for m in per)
    metrics["feasible"] = all(m["feasible"] for m in per)
    metrics.update(min_separation=tm["min_separation"], separation_kept=tm["separation_kept"], uavs=per,
                   truth=team.flights[0].truth.name)
    attempts = [p for f in team.flights for p in f.attempts]
    first = take_off_x(problem, flight_params, team.flights[0].plans[0])
    return _flight_result(spec, problem, first, attempts, metrics, elapsed), metrics


def take_off_x(problem, params: FlightParams, plan) -> np.ndarray:
    """The take-off plan as the problem's decision vector (Section 2.3): its own with the Cartesian
    encoding; with the spherical one (whose waypoints need not lie on the planes ``x'_k``) where
    its route crosses the planes, clipped to the bounds (the re-encoding of a warm start). The
    spherical vector itself stays in the flight's plans."""
    if params.encoding == "cartesian":
        return plan.x
    from .replan import plane_crossings

    lat, z = plane_crossings(problem.scenario, plan.waypoints)
    return np.clip(np.concatenate([lat, z]), problem.lower, problem.upper)


def _flight_result(spec, problem, first_x, attempts, metrics, elapsed) -> Result:
    """The :class:`~metaswarm.Result` of a flight's run: the take-off plan's ``x``, the true cost,
    and one history point per plan made (its FEs and predicted cost)."""
    return Result(
        best_x=np.asarray(first_x, dtype=float), best_cost=metrics["true_cost"],
        evaluations=metrics["evaluations"], iterations=len(attempts), stop_reason="arrived",
        seed=spec.seed, elapsed_s=elapsed,
        history_iterations=np.arange(len(attempts), dtype=np.int64),
        history_evaluations=np.cumsum([p.evaluations for p in attempts]).astype(np.int64),
        history_best=np.asarray([p.predicted_cost for p in attempts], dtype=float),
        algorithm=spec.algorithm.label, problem=problem.name, params=dict(getattr(spec.algorithm, "params", {})),
    )


FLIGHT = RunKind("flight", FlightRunParams, execute_flight,
                 "fly the plan in a world that differs from its model, replanning on the way (open loop: replan_every = none)")
