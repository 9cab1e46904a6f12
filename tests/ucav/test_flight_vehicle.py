"""The vehicle and its sensors in a flight: sensing range, zone position noise, climb and dive
limits, the minimum height above the terrain, and planning latency in simulated time."""

import math

import numpy as np
import pytest

from metaswarm.tools.config import algorithm_spec
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.flight import FlightParams, flight_metrics, fly, observe
from metaswarm_ucav.flight.replan import climb_violation, vehicle_penalty
from metaswarm_ucav.flight.run_kind import bundled_truth
from metaswarm_ucav.flight.simulate import Flight, Plan
from metaswarm_ucav.smoothing import smooth_path
from metaswarm_ucav.truth import Truth, World

SMALL = dict(budget=150, initial_budget=300, check_every=2.0, measure_step=0.2, sample_step=1.0, replan_every=10.0)
ALG = algorithm_spec({"name": "de", "population_size": 10})


def test_climb_and_dive_limits_measure_the_steepest_excess():
    W = np.array([[[0.0, 0.0, 0.0], [10.0, 0.0, 10.0], [20.0, 0.0, 10.0 - 10.0 * math.tan(math.radians(20))]]])
    assert climb_violation(W, 30.0, None)[0] == pytest.approx(math.radians(15))
    assert climb_violation(W, None, 10.0)[0] == pytest.approx(math.radians(10))
    assert climb_violation(W, 50.0, 25.0)[0] == 0
    sc = bundled_scenario("case1")
    assert vehicle_penalty(sc, W, FlightParams(max_climb=30.0))[0] >= sc.penalty
    assert vehicle_penalty(sc, W, FlightParams())[0] == 0


def test_sensing_range_hides_far_zones_after_take_off_and_noise_is_seeded():
    sc = bundled_scenario("case1")
    w = World(sc)
    far = (-500.0, -500.0, 0.0)
    assert len(observe(w, 0.0, 1.0, prior=sc, position=far, sensing_range=1.0)) == len(sc.zones)   # the model
    assert observe(w, 5.0, 1.0, position=far, sensing_range=1.0) == []
    c = np.asarray(sc.zones[0].center_at(5.0))
    near = (c[0] + sc.zones[0].radius + 0.5, c[1], 0.0)
    assert len(observe(w, 5.0, 1.0, position=near, sensing_range=1.0)) >= 1
    a = observe(w, 5.0, 1.0, noise=0.5, seed=1)
    b = observe(w, 5.0, 1.0, noise=0.5, seed=1)
    c2 = observe(w, 5.0, 1.0, noise=0.5, seed=2)
    exact = observe(w, 5.0, 1.0)
    assert [z.center for z in a] == [z.center for z in b] != [z.center for z in c2]
    off = np.array([np.subtract(z.center, e.center) for z, e in zip(a, exact)])
    assert 0 < np.abs(off).max() < 5 * 0.5


def test_min_height_is_measured_and_certified():
    sc = bundled_scenario("case1")
    terrain = sc.terrain_model
    S, T = sc.start_point, sc.target_point
    xs = np.linspace(S[0], T[0], 60)
    ys = np.linspace(S[1], T[1], 60)
    pts = np.stack([xs, ys, terrain.height(xs, ys) + 0.5], axis=1)
    pts[0], pts[-1] = S, T
    sm = smooth_path(pts, speed=1.0, spacing=0.25)
    times = sm.distance.copy()
    plan = Plan(0, 0.0, "take-off", S, pts, np.zeros(2), 0.0, 0.0, 10, 1.0, [], sm)
    truth = Truth()
    make = lambda h: Flight(sc, truth, World(sc, truth), FlightParams(replan_every=None, min_height=h), "x", 0,  # noqa: E731
                            [plan], times, sm.points, np.zeros(times.size, dtype=int), (0, 0), [plan], sm.points,
                            np.zeros(times.size - 1))
    low, high = flight_metrics(make(0.2)), flight_metrics(make(2.0))
    assert low["below_min_height"] >= low["under_length"]
    assert high["below_min_height"] > 0.5 * sm.length


def test_latency_plans_from_where_the_ucav_will_be():
    sc, truth = bundled_scenario("case1"), bundled_truth("case1-turn-popup")
    f = fly(sc, truth, ALG, FlightParams(**SMALL, latency=1.0), seed=2)
    replans = f.attempts[1:]
    assert replans
    for prev, p in zip(f.attempts, replans):                 # decided on a check (every 2), flown 1 later
        gap = (p.time - 1.0 - prev.time) / 2.0
        assert gap >= 1 - 1e-9 and gap == pytest.approx(round(gap))
    for plan in f.plans[1:]:                                  # each replan starts on the track, when flown
        k = int(np.searchsorted(f.times, plan.time))
        assert np.allclose(f.points[k], plan.start)


def test_coinciding_points_have_no_climb_angle():
    W = np.array([[[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [5.0, 0.0, -1e-15], [10.0, 0.0, 0.0]]])
    assert climb_violation(W, 10.0, 10.0)[0] == 0
