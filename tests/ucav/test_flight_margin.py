"""The safety margin around zones (``zone_margin``): the planner's model of the zones is every
radius + m, the measured time inside zones stays on the true radii, and margin 0 is the flight
as it was before the option existed."""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.tools.config import algorithm_spec
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.cost import cost_model
from metaswarm_ucav.flight import FlightParams, flight_metrics, fly, observe
from metaswarm_ucav.flight.output import flight_record
from metaswarm_ucav.flight.replan import belief_scenario
from metaswarm_ucav.flight.run_kind import bundled_truth
from metaswarm_ucav.flight.sensing import with_margin
from metaswarm_ucav.flight.simulate import plan_problem
from metaswarm_ucav.scenario import Zone
from metaswarm_ucav.truth import World

SMALL = dict(budget=150, initial_budget=300, check_every=2.0, measure_step=0.2, sample_step=1.0, replan_every=10.0)
ALG = algorithm_spec({"name": "de", "population_size": 10})
#: The record of ``fly(case1, case1-turn-popup, DE Np = 10, SMALL, seed 2)`` (metrics, plans and
#: attempts, wall times left out) as the flight made it before zone_margin and encoding existed.
RECORD_BEFORE = Path(__file__).resolve().parent / "data" / "flight-default-record.json"
MACHINE_METRICS = ("replan_ms_median", "replan_ms_p95", "replan_ms_max", "takeoff_ms")


def _comparable(flight) -> str:
    record = flight_record(flight)
    for plan in record["plans"] + record["attempts"]:
        plan.pop("wall_ms")
    for key in MACHINE_METRICS:
        record["metrics"].pop(key)
    return json.dumps({k: record[k] for k in ("metrics", "plans", "attempts")}, sort_keys=True)


@pytest.mark.parametrize("options", [{}, {"zone_margin": 0.0, "encoding": "cartesian"}], ids=["defaults", "explicit"])
def test_margin_0_and_the_cartesian_encoding_fly_the_flight_as_before(options):
    sc, truth = bundled_scenario("case1"), bundled_truth("case1-turn-popup")
    flight = fly(sc, truth, ALG, FlightParams(**SMALL, **options), seed=2)
    before = json.dumps(json.loads(RECORD_BEFORE.read_text()), sort_keys=True)
    assert _comparable(flight) == before
    assert flight_record(flight)["params"]["zone_margin"] == 0.0


def test_with_margin_inflates_radii_only():
    zones = [Zone(center=(1.0, 2.0), radius=3.0, velocity=(0.5, -0.25)), Zone(center=(7.0, 8.0), radius=1.0)]
    assert with_margin(zones, 0.0) is zones
    wide = with_margin(zones, 1.5)
    assert [z.radius for z in wide] == [4.5, 2.5]
    assert [(z.center, z.velocity) for z in wide] == [(z.center, z.velocity) for z in zones]


def test_each_plan_predicts_the_zone_term_of_the_problem_with_radii_plus_the_margin():
    sc, truth = bundled_scenario("case1"), bundled_truth("case1-turn-popup")
    m = 1.5
    flight = fly(sc, truth, ALG, FlightParams(**SMALL, zone_margin=m), seed=2)
    assert flight_record(flight)["params"]["zone_margin"] == m
    plain = FlightParams(**SMALL)
    world = World(sc, truth)
    assert len(flight.attempts) > 2
    grew = 0
    for p in flight.attempts:
        observed = observe(world, p.time, plain.estimator_window, prior=sc, position=p.start)
        assert [z.radius for z in p.zones] == pytest.approx([z.radius + m for z in observed])
        wide = [Zone(center=z.center, radius=z.radius + m, velocity=z.velocity) for z in observed]
        with_radii_plus_m = plan_problem(sc, wide, p.start, p.heading, p.flown, plain)
        terms = with_radii_plus_m.terms(p.x)
        assert float(terms.L_inside[0]) == pytest.approx(p.predicted_inside, rel=1e-12, abs=1e-12)
        assert float(with_radii_plus_m.total(p.x)[0]) == pytest.approx(p.predicted_cost, rel=1e-12)
        true_radii = plan_problem(sc, observed, p.start, p.heading, p.flown, plain).terms(p.x)
        assert float(true_radii.L_inside[0]) <= p.predicted_inside + 1e-9
        grew += float(true_radii.L_inside[0]) < p.predicted_inside - 1e-9
    assert grew >= 1     # the margin changed what some plan predicted
    # the measurement is on the true radii: the flight's world is the truth's, not the planner's
    assert np.array_equal(flight.world.radius, world.radius)
    metrics = flight_metrics(flight)
    assert metrics["time_inside"] >= 0 and np.isfinite(metrics["true_cost"])


def test_a_negative_margin_is_refused():
    with pytest.raises(ValueError, match="zone_margin"):
        FlightParams(zone_margin=-1.0)


SC = bundled_scenario("case1")
coordinate = st.floats(0.0, 100.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(points=st.lists(st.tuples(coordinate, coordinate, st.floats(0.0, 10.0)), min_size=1, max_size=5),
       zones=st.lists(st.tuples(coordinate, coordinate, st.floats(0.5, 15.0), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
                      min_size=1, max_size=4),
       margins=st.tuples(st.floats(0.0, 10.0), st.floats(0.0, 10.0)))
def test_a_bigger_margin_never_shrinks_the_modelled_zone_intersection(points, zones, margins):
    small, big = sorted(margins)
    W = np.array([SC.start_point, *points, SC.target_point])[None]
    zs = [Zone.model_construct(center=(x, y), radius=r, velocity=(vx, vy)) for x, y, r, vx, vy in zones]

    def inside(m: float) -> float:
        belief = belief_scenario(SC, SC.start_point, with_margin(zs, m), SC.max_length, 1)
        return float(cost_model(belief).terms(W, 1.0).L_inside[0])

    assert inside(big) >= inside(small) - 1e-9
