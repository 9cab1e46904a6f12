"""Replans under the flight's constraint method: adoption, the lead point, the warm-start seed,
and the untimed warm-up (flight/simulate.py, flight/replan.py)."""

import numpy as np
import pytest
from pydantic import ValidationError

from metaswarm.constraints import method_named
from metaswarm.tools.config import algorithm_spec
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.flight import FlightParams, flight_metrics, fly
from metaswarm_ucav.flight.replan import lead_distance
from metaswarm_ucav.flight.run_kind import bundled_truth

SMALL = dict(budget=150, initial_budget=300, check_every=2.0, measure_step=0.2, sample_step=1.0, replan_every=6.0)
ALG = algorithm_spec({"name": "de", "population_size": 10})


@pytest.fixture(scope="module")
def flight():
    return fly(bundled_scenario("case1"), bundled_truth("case1-turn-popup"), ALG, FlightParams(**SMALL), seed=3)


def test_a_replan_is_flown_exactly_when_the_rule_judges_it_better(flight):
    rule = method_named("feasibility").make_rule(None, None)
    replans = flight.attempts[1:]
    assert replans, "the flight made no replan"
    for p in replans:
        expected = bool(rule.better(p.predicted[0], p.predicted[1], p.current[0], p.current[1]))
        assert p.adopted == expected
        assert p.decision.startswith("adopted" if expected else "kept the current route")
    assert [p for p in flight.attempts if p.adopted] == flight.plans
    m = flight_metrics(flight)
    assert m["rejected"] == sum(not p.adopted for p in flight.attempts)
    assert m["replans"] == len(flight.plans) - 1


def test_adopt_always_flies_every_replan():
    f = fly(bundled_scenario("case1"), bundled_truth("case1-turn-popup"), ALG,
            FlightParams(**SMALL, adopt="always"), seed=3)
    assert all(p.adopted for p in f.attempts) and f.plans == f.attempts


def test_the_lead_point_is_never_moved(flight):
    sc = flight.scenario
    full = FlightParams(**SMALL).lead_for(sc.ucav.min_turn_radius)
    for p in flight.attempts[1:]:
        H = p.start + p.lead * p.heading / np.linalg.norm(p.heading)
        assert np.allclose(p.waypoints[1], H, atol=1e-12)          # not raised, not moved
        assert p.lead in [full / 2 ** k for k in range(FlightParams().lead_halvings + 1)]


def test_the_lead_is_halved_until_its_segment_is_clear():
    sc = bundled_scenario("case1")
    Q = np.array([40.0, 40.0, float(sc.terrain_model.height(40.0, 40.0)) + 0.3])
    down = np.array([1.0, 0.0, -0.2])                              # diving into the ground
    ell = lead_distance(sc, Q, down, 8.0, 3, 0.5)
    assert ell < 8.0
    H = Q + ell * down / np.linalg.norm(down)
    under, _ = sc.terrain_model.under_length(Q[None], H[None], 0.5)
    assert under[0] == 0 or ell == 1.0
    assert lead_distance(sc, Q + [0, 0, 50.0], [1.0, 0.0, 0.0], 8.0, 3, 0.5) == 8.0


def test_the_warm_start_seed_is_judged_and_never_worse_than_as_re_encoded(flight):
    rule = method_named("feasibility").make_rule(None, None)
    for p in flight.attempts[1:]:
        s = p.seed
        assert not rule.better(s["objective"], s["violation"], s["chosen_objective"], s["chosen_violation"])


def test_the_warm_up_changes_nothing_under_an_evaluation_budget():
    sc, truth = bundled_scenario("case1"), bundled_truth("case1-turn-popup")
    a = fly(sc, truth, ALG, FlightParams(**SMALL, warm_up=False), seed=5)
    b = fly(sc, truth, ALG, FlightParams(**SMALL), seed=5)
    assert [p.time for p in a.attempts] == [p.time for p in b.attempts]
    assert np.array_equal(a.points, b.points)


def test_an_unknown_adoption_method_is_refused():
    with pytest.raises(ValidationError, match="unknown constraint method 'feasable'"):
        FlightParams(adopt_method="feasable")


def test_the_open_loop_of_a_closed_flight_is_the_open_loop_flight():
    from metaswarm_ucav.flight.paired import open_loop_of

    sc, truth = bundled_scenario("case1"), bundled_truth("case1-turn-popup")
    closed = fly(sc, truth, ALG, FlightParams(**SMALL), seed=6)
    flown_open = fly(sc, truth, ALG, FlightParams(**{**SMALL, "replan_every": None}), seed=6)
    derived = open_loop_of(closed)
    assert np.array_equal(derived.points, flown_open.points)
    a, b = flight_metrics(derived), flight_metrics(flown_open)
    assert {k: a[k] for k in ("time_inside", "under_length", "true_cost", "feasible")} == \
           {k: b[k] for k in ("time_inside", "under_length", "true_cost", "feasible")}
