"""The spherical-vector encoding of a flight's plans (``encoding = "spherical"``, flight/encoding.py):
decoding inverts encoding, warm starts re-encode the route, a flight flies and certifies its
track with either encoding, and ``fly --encoding`` checks its value."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from metaswarm.cli.main import main
from metaswarm.tools.config import algorithm_spec
from metaswarm_spso.benchmark import SpsoProblem, spherical_nodes, spherical_vector
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.flight import FlightParams, flight_metrics, fly, observe
from metaswarm_ucav.flight.encoding import SphericalPlanProblem
from metaswarm_ucav.flight.replan import belief_scenario
from metaswarm_ucav.flight.simulate import plan_problem
from metaswarm_ucav.flight.run_kind import bundled_truth, take_off_x
from metaswarm_ucav.problem import UcavProblem
from metaswarm_ucav.truth import World

SMALL = dict(budget=150, initial_budget=300, check_every=2.0, measure_step=0.2, sample_step=1.0, replan_every=10.0)
ALG = algorithm_spec({"name": "de", "population_size": 10})
SC = bundled_scenario("case1")


def _replan_problem(Q, heading, lead=2.0, D=4):
    zones = observe(World(SC), 0.0, 1.0, prior=SC)
    belief = belief_scenario(SC, Q, zones, SC.max_length, D)
    return SphericalPlanProblem(belief, 1.0, heading=heading, lead_distance=lead)


@settings(max_examples=80, deadline=None)
@given(shares=st.lists(st.tuples(st.floats(0.0, 0.3), st.floats(0.0, 1.0), st.floats(0.0, 1.0)), min_size=4, max_size=4),
       start=st.tuples(st.floats(30.0, 60.0), st.floats(30.0, 60.0)), angle=st.floats(-math.pi, math.pi))
def test_decoding_the_encoding_of_a_path_gives_the_path(shares, start, angle):
    z = 0.5 * sum(SC.z_limits)
    problem = _replan_problem((start[0], start[1], z), (math.cos(angle), math.sin(angle), 0.0))
    lo, hi = problem.lower, problem.upper
    n = problem.waypoint_count
    r, psi, phi = (np.array([s[i] for s in shares]) for i in range(3))
    x = np.concatenate([r * hi[:n], lo[n:2 * n] + psi * (hi[n:2 * n] - lo[n:2 * n]), lo[2 * n:] + phi * (hi[2 * n:] - lo[2 * n:])])
    path = problem.waypoints(x)[0]
    inside = (path > problem.map_lower + 1e-9) & (path < problem.map_upper - 1e-9)
    assume(inside.all())          # no clipping: every such path is one the encoding reaches
    again = problem.waypoints(problem.encode(path))[0]
    assert np.allclose(again, path, rtol=0, atol=1e-9)
    polyline = problem.decode(x).waypoints
    assert np.array_equal(polyline[0], problem.start) and np.array_equal(polyline[1], problem.lead_point)
    assert np.array_equal(polyline[-1], SC.target_point) and np.array_equal(polyline[2:-1], path)


def test_the_spso_problem_decodes_with_the_shared_functions():
    problem = SpsoProblem(representation="spherical")
    X = np.random.default_rng(0).uniform(problem.lower, problem.upper, (5, problem.dimension))
    nodes = spherical_nodes(X, problem.scenario.start, problem.map_lower, problem.map_upper)
    assert np.array_equal(problem.polylines(X)[:, 1:-1], nodes)
    for row, path in zip(X, nodes):
        assert np.allclose(spherical_nodes(spherical_vector(path, problem.scenario.start, problem.lower, problem.upper)[None],
                                           problem.scenario.start, problem.map_lower, problem.map_upper)[0], path, atol=1e-9)


def test_the_azimuth_range_is_centred_on_the_target():
    Q = (20.0, 30.0, 0.5 * sum(SC.z_limits))
    problem = _replan_problem(Q, (1.0, 0.0, 0.0))
    n = problem.waypoint_count
    d = SC.target_point - problem.lead_point
    middle = 0.5 * (problem.lower[2 * n:] + problem.upper[2 * n:])
    assert np.allclose(np.sin(middle), d[0] / math.hypot(d[0], d[1]))     # x += r cosψ sinφ
    assert np.allclose(np.cos(middle), d[1] / math.hypot(d[0], d[1]))
    assert np.allclose(problem.upper[:n], 2.0 * np.linalg.norm(d) / n)


def test_a_warm_start_re_encodes_the_route_in_the_spherical_vector():
    Q = np.array([20.0, 30.0, 0.5 * sum(SC.z_limits)])
    T = SC.target_point
    problem = _replan_problem(Q, (T - Q) / np.linalg.norm(T - Q))
    route = np.linspace(Q, T, 50)
    route[:, 2] += 1.5 * np.sin(np.linspace(0, math.pi, 50))
    waypoints = problem.waypoints(problem.encode_route(route))[0]
    for w in waypoints:             # each re-encoded waypoint lies on the route
        a, b = route[:-1], route[1:]
        t = np.clip(((w - a) * (b - a)).sum(1) / ((b - a) ** 2).sum(1), 0, 1)
        assert np.min(np.linalg.norm(a + t[:, None] * (b - a) - w, axis=1)) < 1e-6
    X, dz = problem.raised_seeds(problem.encode_route(route), 3)
    raised = problem.waypoints(X)
    assert X.shape == (4, 3 * problem.waypoint_count)
    z_min, z_max = SC.z_limits
    assert dz == pytest.approx((z_max - z_min) / 16)
    expected = np.clip(raised[0, :, 2] + np.arange(4)[:, None] * dz, z_min, z_max)
    assert np.allclose(raised[:, :, 2], expected) and np.allclose(raised[:, :, :2], raised[0, :, :2])


@pytest.mark.parametrize("encoding", ["cartesian", "spherical"])
def test_a_short_flight_with_each_encoding_flies_and_certifies_its_track(encoding):
    sc, truth = bundled_scenario("case1"), bundled_truth("case1-turn-popup")
    params = FlightParams(**SMALL, encoding=encoding)
    flight = fly(sc, truth, ALG, params, seed=2)
    metrics = flight_metrics(flight)
    assert metrics["under_length"] == 0 and metrics["feasible"]
    assert len(flight.attempts) > 2 and flight.plans[-1].waypoints[-1].tolist() == list(sc.target_point)
    per_waypoint = 3 if encoding == "spherical" else 2
    for p in flight.attempts:
        problem = plan_problem(sc, p.zones, p.start, p.heading, p.flown, params)
        assert p.x.shape == (per_waypoint * problem.waypoint_count,)
        assert np.array_equal(problem.decode(p.x).waypoints, p.waypoints)
        if p.heading is not None:
            assert p.seed is not None        # the warm start was re-encoded and judged


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def test_fly_help_names_the_encoding(capsys):
    assert _exit_code(["fly", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--encoding" in out and "spherical" in out


@pytest.mark.parametrize("argv, message", [
    (["--encoding", "polar"], "invalid choice: 'polar'"),
    (["--flight-set", "encoding=polar"], "encoding"),
    (["--flight-set", "zone_margin=-1"], "zone_margin"),
])
def test_bad_encoding_or_margin_exits_2_with_a_clear_message(argv, message, capsys):
    assert _exit_code(["fly", "--problem", "ucav-case1", "--algorithm", "de"] + argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


SPHERICAL_EXPERIMENT = """
title = "spherical flights"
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
encoding = "spherical"
zone_margin = 1.0
[reports]
measure = "time_inside"
convergence = false
[[problems]]
name = "ucav-case1"
run = { truth = "case1-turn-popup" }
[[algorithms]]
name = "de"
population_size = 10
"""


def test_a_spherical_flight_in_an_experiment_reports_the_take_off_route_in_the_problems_vector(tmp_path, capsys):
    from metaswarm.experiments import load_experiment, read_record, run_experiment

    spec = tmp_path / "flights.toml"
    spec.write_text(SPHERICAL_EXPERIMENT)
    run_experiment(load_experiment(spec), tmp_path / "out", workers=1, progress=False)
    assert "failed" not in capsys.readouterr().err
    assert "solution figures" not in (tmp_path / "out" / "REPORT.md").read_text()   # the notes of a failed figure
    (path,) = (tmp_path / "out" / "records").rglob("run-*.json")
    record = read_record(path)
    assert record["run_spec"]["run"]["encoding"] == "spherical" and record["run_spec"]["run"]["zone_margin"] == 1.0
    x = np.asarray(record["result"]["best_x"])
    problem = bundled_scenario("case1")
    assert x.shape == (2 * problem.waypoints,)
    params = FlightParams(**SMALL, encoding="spherical")
    S, T = problem.start_point, problem.target_point
    route = np.linspace(S, T, 40)
    route[1:-1, 2] += 1.5 * np.sin(np.linspace(0, math.pi, 40))[1:-1]
    plan = SimpleNamespace(x=np.zeros(3 * problem.waypoints), waypoints=route)
    ucav = UcavProblem(problem)
    on_planes = ucav.decode(take_off_x(ucav, params, plan)).waypoints[1:-1]
    for w in on_planes:     # where the take-off route crosses the planes x'_k
        a, b = route[:-1], route[1:]
        t = np.clip(((w - a) * (b - a)).sum(1) / ((b - a) ** 2).sum(1), 0, 1)
        assert np.min(np.linalg.norm(a + t[:, None] * (b - a) - w, axis=1)) < 1e-6
    cartesian = SimpleNamespace(x=np.arange(2.0 * problem.waypoints), waypoints=route)
    assert take_off_x(ucav, FlightParams(**SMALL), cartesian) is cartesian.x


def test_velocity_noise_too_fine_for_the_horizon_is_refused_naming_noise_interval():
    """A ``noise_interval`` that cuts the horizon into too many intervals is sized before any
    allocation and refused naming the field (it was a bare out-of-memory message)."""
    from metaswarm.base.errors import LimitError
    from metaswarm_ucav.truth import Truth

    truth = Truth.model_validate({"zones": [{"zone": 1, "noise": 0.1}], "noise_interval": 1e-12})
    with pytest.raises(LimitError, match=r"truth 'truth': the velocity noise of zone 1 \(noise_interval = 1e-12 over "
                                         r"a horizon of .*intervals\) needs about .* of memory"):
        World(SC, truth)
    assert World(SC, Truth.model_validate({"zones": [{"zone": 1, "noise": 0.1}], "noise_interval": 0.5})).zone_count


@pytest.mark.parametrize("data, message", [
    ({"zones": [{"zone": 1, "noise": 1e300}]}, "zones.0.noise = 1e+300: values beyond ±1e+100 are not supported"),
    ({"popups": [{"appears_at": 1.0, "center": [50.0, 1e200], "radius": 2.0}]}, "popups.0.center.1 = 1e+200"),
])
def test_truth_values_beyond_the_scenario_extent_are_refused(data, message):
    from metaswarm.base.errors import ConfigError
    from metaswarm_ucav.truth import truth_from_mapping

    with pytest.raises(ConfigError, match=message.replace("+", r"\+").replace(".", r"\.")):
        truth_from_mapping(data)


def test_a_zone_margin_beyond_the_scenario_extent_is_refused(capsys):
    from metaswarm.cli.main import main

    assert main(["fly", "--problem", "ucav-case1", "--algorithm", "pso", "--flight-set", "zone_margin=1e300"]) == 2
    assert "zone_margin = 1e+300 is invalid: must be at most 1e+100" in capsys.readouterr().err
