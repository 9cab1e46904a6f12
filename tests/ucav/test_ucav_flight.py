"""Flights: the true world, the estimator, the replan problem, the warm start, the closed loop,
the measurements, ``metaswarm fly`` and the ``flight`` run kind in experiments."""

import json
import math
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import ConfigError
from metaswarm.cli.main import main
from metaswarm.tools.config import RunSpec, algorithm_spec
from metaswarm.experiments import load_experiment, read_record, run_experiment
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.flight import FlightParams, flight_metrics, fly, observe
from metaswarm_ucav.flight.replan import ReplanProblem, SeedRows, belief_scenario, warm_started
from metaswarm_ucav.flight.run_kind import BUNDLED_TRUTHS, bundled_truth
from metaswarm_ucav.flight.simulate import Flight, Plan
from metaswarm_ucav.scenario import Scenario, Zone, scenario_from_mapping
from metaswarm_ucav.smoothing import smooth_path
from metaswarm_ucav.truth import Truth, World, truth_from_mapping

#: a flight small enough for a unit test
SMALL = dict(budget=150, initial_budget=300, check_every=2.0, measure_step=0.2, sample_step=1.0)
ALG = algorithm_spec({"name": "de", "population_size": 10})
MACHINE = {"replan_ms_median", "replan_ms_p95", "replan_ms_max", "takeoff_ms"}


def popup_truth(at=12.0):
    return truth_from_mapping({
        "name": "t", "zones": [{"zone": 1, "changes": [{"time": 10.0, "velocity": [1.0, 0.0]}], "noise": 0.05}],
        "popups": [{"appears_at": at, "center": [30.0, 60.0], "radius": 5.0}], "seed": 3})


# ------------------------------------------------------------------------------------- truth
def test_world_moves_piecewise_linearly_and_popups_appear_at_their_time():
    sc = bundled_scenario("case1")
    truth = truth_from_mapping({"zones": [{"zone": 2, "changes": [{"time": 10.0, "velocity": [1.0, -0.5]}]}],
                                "popups": [{"appears_at": 20.0, "center": [50.0, 50.0], "radius": 4.0,
                                            "velocity": [0.0, 1.0]}]})
    w = World(sc, truth)
    z2 = sc.zones[1]
    expected = np.asarray(z2.center) + 10 * np.asarray(z2.velocity) + 5 * np.array([1.0, -0.5])
    assert np.allclose(w.centers(15.0)[0, 1], expected)
    assert np.allclose(w.centers(15.0)[0, 0], sc.zones[0].center_at(15.0))   # not in the truth: as modelled
    assert w.exists([19.9, 20.0]).tolist() == [[True] * 5 + [False], [True] * 6]
    assert np.allclose(w.centers(23.0)[0, 5], [50.0, 53.0])
    assert w.inside([25.0, 25.0], [[50.0, 55.0], [50.0, 61.0]]).tolist() == [True, False]


def test_velocity_noise_is_seeded():
    sc = bundled_scenario("case1")
    noisy = lambda seed: World(sc, truth_from_mapping({"zones": [{"zone": 1, "noise": 0.1}], "seed": seed}))  # noqa: E731
    t = np.linspace(0, 50, 11)
    assert np.array_equal(noisy(1).centers(t), noisy(1).centers(t))
    assert not np.allclose(noisy(1).centers(t)[:, 0], noisy(2).centers(t)[:, 0])
    assert np.allclose(noisy(1).centers(t)[:, 1:], World(sc).centers(t)[:, 1:])


@pytest.mark.parametrize("data, message", [
    ({"zones": [{"zone": 9}]}, "zone 9 does not exist"),
    ({"zones": [{"zone": 1, "changes": [{"time": 5, "velocity": [0, 0]}, {"time": 2, "velocity": [0, 0]}]}]},
     "increasing order of time"),
    ({"zones": [{"zone": 1}, {"zone": 1}]}, "each zone may appear once"),
    ({"popups": [{"appears_at": -1, "center": [0, 0], "radius": 1}]}, "appears_at"),
    ({"colour": "red"}, "colour"),
])
def test_bad_truths_are_one_line_errors(data, message):
    with pytest.raises(ConfigError) as info:
        World(bundled_scenario("case1"), truth_from_mapping(data))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_bundled_truths_and_a_truth_inside_a_scenario_file():
    for name in BUNDLED_TRUTHS:
        truth = bundled_truth(name)
        World(bundled_scenario(name.split("-")[0]), truth)
        assert truth.zones and truth.popups
    data = bundled_scenario("case2").model_dump(mode="json")
    data["truth"] = {"name": "embedded", "popups": [{"appears_at": 5, "center": [40, 40], "radius": 3}]}
    assert scenario_from_mapping(data).truth.name == "embedded"


# ------------------------------------------------------------------------------------- estimator
def test_observe_estimates_velocity_from_the_last_displacement():
    sc = bundled_scenario("case1")
    w = World(sc, popup_truth(at=12.0))
    assert [z.velocity for z in observe(w, 0.0, 1.0, prior=sc)] == [z.velocity for z in sc.zones]
    seen = observe(w, 10.5, 1.0)
    assert len(seen) == 5                                   # the pop-up does not exist yet
    assert np.allclose(seen[0].velocity, np.asarray(w.centers(10.5)[0, 0] - w.centers(9.5)[0, 0]))
    assert np.allclose(seen[1].velocity, sc.zones[1].velocity)
    assert np.allclose(seen[0].center, w.centers(10.5)[0, 0])
    at_popup = observe(w, 12.0, 1.0)
    assert len(at_popup) == 6 and at_popup[5].velocity == (0.0, 0.0)


# ------------------------------------------------------------------------------------- replan problem
def _replan(heading=(0.6, 0.8, 0.0), start=(20.0, 30.0, 2.0)):
    sc = bundled_scenario("case1")
    belief = belief_scenario(sc, start, list(sc.zones), sc.max_length, 6)
    return sc, ReplanProblem(belief, heading, 8.0, 0.5)


def test_replan_route_starts_at_the_position_along_the_heading():
    _, p = _replan()
    W = p.polylines(np.tile((p.lower + p.upper) / 2, (3, 1)))
    assert W.shape == (3, 6 + 3, 3)
    assert np.allclose(W[:, 0], [20.0, 30.0, 2.0])
    assert np.allclose(W[:, 1] - W[:, 0], 8.0 * np.array([0.6, 0.8, 0.0]))
    assert np.allclose(W[:, -1], bundled_scenario("case1").target_point)


@settings(max_examples=25)
@given(st.lists(st.floats(0, 1), min_size=12, max_size=12))
def test_encode_route_inverts_decode(u):
    _, p = _replan()
    x = p.lower + np.asarray(u) * (p.upper - p.lower)
    assert np.allclose(p.encode_route(p.decode(x).waypoints[1:]), x, atol=1e-7)


def test_turning_back_against_the_heading_is_penalised():
    sc, p = _replan(heading=(0.0, -1.0, 0.0))     # flying away from T
    H = p.lead_point
    ahead = [H + [0.0, 10.0 * k, 0.0] for k in range(1, 7)]           # straight back past Q
    x = p.encode_route(np.vstack([H, ahead, sc.target_point]))
    sharp = p.terms(x)
    assert sharp.N_impossible[0] >= 1 and sharp.smoothing[0] > sc.penalty


def test_warm_start_puts_the_previous_plan_into_the_first_population():
    _, p = _replan()
    row = p.lower + 0.3 * (p.upper - p.lower)
    opt = warm_started(ALG.build(), row, share=0.3, jitter=0.0)
    assert any(isinstance(s, SeedRows) for s in opt.init.steps)
    opt.start(p, None, seed=1)
    first = opt.ask()
    assert np.allclose(first[0], row) and np.allclose(first[:3], row)   # ceil(0.3 · 10) rows, no jitter
    assert not np.allclose(first[3], row)
    r = warm_started(ALG.build(), row, share=0.3, jitter=0.0).run(p, None, 1)
    assert r.best_cost <= p.total(row[None])[0]


# ------------------------------------------------------------------------------------- the loop
def test_open_loop_flies_one_plan_closed_loop_replans_at_the_popup():
    sc = bundled_scenario("case1")
    truth = popup_truth(at=12.0)
    open_ = fly(sc, truth, ALG, FlightParams(replan_every=None, **SMALL), seed=4)
    assert len(open_.plans) == 1 and open_.plans[0].reason == "take-off"
    closed = fly(sc, truth, ALG, FlightParams(replan_every=30.0, on_conflict=False, **SMALL), seed=4)
    reasons = [(p.time, p.reason) for p in closed.plans]
    assert reasons[:3] == [(0.0, "take-off"), (12.0, "pop-up"), (42.0, "periodic")]
    assert np.array_equal(closed.plans[0].waypoints, open_.plans[0].waypoints)   # same take-off plan
    for prev, plan in zip(closed.plans, closed.plans[1:]):                       # each replan starts on the track
        k = np.searchsorted(closed.times, plan.time)
        assert np.allclose(closed.points[k], plan.start)
        assert plan.evaluations == 150 + FlightParams().seed_raises + 1   # the budget and the seed judgements
    assert np.allclose(closed.points[-1], sc.target_point)
    assert np.all(np.diff(closed.times) > 0)
    step = np.linalg.norm(np.diff(closed.points, axis=0), axis=1)
    assert np.all(step <= sc.ucav.speed * np.diff(closed.times) + 1e-9)          # never faster than its speed


def test_a_flight_is_deterministic_for_a_seed():
    sc = bundled_scenario("case2")
    params = FlightParams(replan_every=25.0, on_conflict=False, **SMALL)
    a, b = (fly(sc, bundled_truth("case2-turn-popup"), ALG, params, seed=5) for _ in range(2))
    c = fly(sc, bundled_truth("case2-turn-popup"), ALG, params, seed=6)
    ma, mb = ({k: v for k, v in flight_metrics(f).items() if k not in MACHINE} for f in (a, b))
    assert ma == mb and np.array_equal(a.points, b.points)
    assert [p.x.tolist() for p in a.plans] == [p.x.tolist() for p in b.plans]
    assert not np.array_equal(a.plans[0].x, c.plans[0].x)


def test_measurements_of_a_straight_track_through_a_fixed_zone():
    """The track S → T crosses a fixed zone centered on it: time inside = chord / speed."""
    sc = scenario_from_mapping({"start": [10, 10, 30], "target": [10, 90, 30], "zones": [],
                                "terrain": {"a": 0.2, "b": 0.1}, "ucav": {"speed": 2.0}})
    truth = Truth(popups=({"appears_at": 0.0, "center": (13.0, 50.0), "radius": 5.0},))
    W = np.array([sc.start_point, sc.target_point])
    sm = smooth_path(W, speed=2.0, spacing=0.25)
    plan = Plan(0, 0.0, "take-off", W[0], W, np.zeros(2), 0.0, 0.0, 10, 1.0, [], sm)
    times = np.arange(0, 40.0 + 1e-9, 0.01)
    points = np.stack([np.full_like(times, 10.0), 10.0 + 2.0 * times, np.full_like(times, 30.0)], axis=1)
    f = Flight(sc, truth, World(sc, truth), FlightParams(replan_every=None), "x", 0, [plan], times, points,
               np.zeros(times.size, dtype=int), (0, 0))
    m = flight_metrics(f)
    chord = 2 * math.sqrt(5.0**2 - 3.0**2)
    assert m["length_inside"] == pytest.approx(chord, abs=0.05)
    assert m["time_inside"] == pytest.approx(chord / 2.0, abs=0.03)
    assert m["flown_length"] == pytest.approx(80.0)
    assert m["min_clearance"] > 0 and m["feasible"]
    assert m["true_cost"] == pytest.approx(0.0 + (30.0 - sc.z_limits[0]) / (sc.z_limits[1] - sc.z_limits[0])
                                           + min(1.0, chord / 10.0), abs=0.01)
    assert m["replans"] == 0 and m["replan_ms_median"] is None


# ------------------------------------------------------------------------------------- metaswarm fly
def test_fly_command_writes_its_files(tmp_path, capsys):
    truth = tmp_path / "truth.toml"
    truth.write_text('[[popups]]\nappears_at = 8.0\ncenter = [30.0, 50.0]\nradius = 5.0\n')
    out = tmp_path / "out"
    code = main(["fly", "--problem", "ucav-case3", "--algorithm", "de", "--algorithm-set", "population_size=10",
                 "--replan-every", "40", "--budget", "150", "--truth", str(truth), "--seed", "2", "--out", str(out),
                 "--flight-set", "check_every=2", "--flight-set", "measure_step=0.5", "--frames", "4", "--no-video"])
    assert code == 0
    text = capsys.readouterr().out
    assert "(pop-up)" in text and "time_inside" in text
    for name in ("flight.json", "trajectory.csv", "plan-history.png", "flight.gif"):
        assert (out / name).stat().st_size > 0
    record = json.loads((out / "flight.json").read_text())
    assert [p["reason"] for p in record["plans"]][:2] == ["take-off", "pop-up"]
    assert record["metrics"]["plans"] == len(record["plans"])
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert rows[0] == "t,x,y,z,plan" and len(rows) > 10


@pytest.mark.parametrize("argv, message", [
    (["--truth", "no-such-truth"], "neither a bundled truth"),
    (["--flight-set", "replan_every=-1"], "replan_every"),
    (["--flight-set", "budget=null"], "give a budget per plan"),
    (["--problem", "sphere"], "not a UCAV problem"),
])
def test_fly_bad_input_exits_2_with_one_line(argv, message, capsys):
    base = ["fly", "--problem", "ucav-case1", "--algorithm", "de"]
    if argv[0] == "--problem":
        base[2] = argv[1]
        argv = []
    assert main(base + argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


# ------------------------------------------------------------------------------------- run kind
FLIGHT_SPEC = """
title = "flights"
seed = 3
runs = 1
[run]
kind = "flight"
budget = 150
initial_budget = 300
check_every = 3.0
measure_step = 0.5
sample_step = 1.0
replan_every = 30.0
[reports]
measure = "time_inside"
convergence = false
solutions = false
pairs = [["DE open", "DE closed"]]
[[problems]]
name = "ucav-case1"
label = "case 1"
run = { truth = "case1-turn-popup" }
[[algorithms]]
name = "de"
label = "DE open"
population_size = 10
run = { replan_every = "none" }
[[algorithms]]
name = "de"
label = "DE closed"
population_size = 10
"""


def _numbers(out):
    rows = {}
    for f in sorted((out / "records").rglob("run-*.json")):
        r = read_record(f)
        rows[str(f.relative_to(out))] = (r["key"], r["run_spec"], r["result"]["best_cost"],
                                         {k: v for k, v in r["metrics"].items() if k not in MACHINE})
    return rows


def test_flights_in_an_experiment_agree_across_workers_and_resume(tmp_path):
    spec = tmp_path / "flights.toml"
    spec.write_text(textwrap.dedent(FLIGHT_SPEC))
    exp = load_experiment(spec)
    run_experiment(exp, tmp_path / "w1", workers=1, progress=False)
    one = _numbers(tmp_path / "w1")
    assert len(one) == 2
    specs = [v[1] for v in one.values()]
    assert {s["kind"] for s in specs} == {"flight"}
    assert sorted(str(s["run"].get("replan_every")) for s in specs) == ["30.0", "none"]
    assert all(s["run"]["truth"] == "case1-turn-popup" for s in specs)
    run_experiment(exp, tmp_path / "w2", workers=2, progress=False)
    assert _numbers(tmp_path / "w2") == one
    stamps = {f: f.stat().st_mtime_ns for f in (tmp_path / "w1" / "records").rglob("run-*.json")}
    run_experiment(exp, tmp_path / "w1", workers=1, progress=False, resume=True)
    assert {f: f.stat().st_mtime_ns for f in stamps} == stamps            # every record reused
    report = (tmp_path / "w1" / "REPORT.md").read_text()
    assert "Compared: the metric time_inside" in report and "| DE open | DE closed |" in report
    for v in one.values():
        again = RunSpec.model_validate(v[1]).execute_kind(None)
        assert again[0].best_cost == v[2]


def test_default_run_kind_keeps_earlier_record_keys():
    spec = RunSpec(problem={"name": "sphere"}, algorithm={"name": "pso"}, seed=1)
    assert set(spec.model_dump(mode="json")) == {"problem", "algorithm", "termination", "seed"}
    flight = RunSpec(problem={"name": "ucav-case1"}, algorithm={"name": "pso"}, kind="flight", run={"budget": 10})
    assert flight.model_dump(mode="json")["kind"] == "flight"
    with pytest.raises(ConfigError, match="execute_kind"):
        flight.execute()


@pytest.mark.parametrize("edit, message", [
    (("[run]\n", "[run]\nbudget_typo = 1\n"), "budget_typo"),
    (('kind = "flight"', 'kind = "fligth"'), "unknown run kind 'fligth'"),
    (('run = { truth = "case1-turn-popup" }', 'run = { kind = "flight" }'), "'kind' is set once"),
    (('pairs = [["DE open", "DE closed"]]', 'pairs = [["DE open", "DE shut"]]'), "unknown algorithm label 'DE shut'"),
])
def test_bad_flight_specs_fail_before_any_run(tmp_path, edit, message, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text(textwrap.dedent(FLIGHT_SPEC).replace(*edit))
    assert main(["experiment", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert not (tmp_path / "out" / "records").exists()


def test_the_bundled_flight_experiment_is_valid(registry):
    from metaswarm.experiments.runner import validate_buildable

    exp = load_experiment(registry.experiment("flight").path)
    validate_buildable(exp, registry)
    section = exp.sections[0]
    assert section.run["kind"] == "flight" and section.reports.measure == "time_inside"
    assert {a.label for a in section.algorithms} >= {"PPPIO open", "PPPIO closed", "PSO closed", "DE open"}
