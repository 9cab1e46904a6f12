"""A team of UCAVs (flight/team.py): starts and targets, the exact separation check, priority
planning that keeps the separation, ``fly --uavs`` and the ``uavs`` field of a flight experiment."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.cli.main import main
from metaswarm.tools.config import algorithm_spec
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.flight import FlightParams
from metaswarm_ucav.flight.run_kind import bundled_truth
from metaswarm_ucav.flight.team import SeparationCheck, fly_team, min_separation, team_metrics, team_scenarios

SMALL = dict(budget=150, initial_budget=300, check_every=2.0, measure_step=0.2, sample_step=1.0, replan_every=10.0)
ALG = algorithm_spec({"name": "de", "population_size": 10})


def test_team_starts_and_targets_are_side_by_side():
    sc = bundled_scenario("case1")
    team = team_scenarios(sc, 3, 6.0)
    S = np.array([s.start[:2] for s in team])
    T = np.array([s.target[:2] for s in team])
    assert np.allclose(S[1], sc.start[:2]) and np.allclose(T[1], sc.target[:2])
    assert np.allclose(np.linalg.norm(np.diff(S, axis=0), axis=1), 6.0)
    assert np.allclose(S - S[1], T - T[1])                                 # same shift at both ends
    ST = np.asarray(sc.target[:2]) - np.asarray(sc.start[:2])
    assert np.allclose((S - S[1]) @ ST, 0.0)                               # perpendicular to S→T


track = st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10)), min_size=2, max_size=6)


@settings(max_examples=80, deadline=None)
@given(track, track, st.floats(0.5, 2.0), st.floats(0.5, 2.0))
def test_min_separation_is_exact_on_piecewise_linear_tracks(a, b, va, vb):
    PA, PB = np.array(a), np.array(b)
    tA = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(PA, axis=0), axis=1))]) / va
    tB = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(PB, axis=0), axis=1))]) / vb
    if np.any(np.diff(tA) <= 1e-9) or np.any(np.diff(tB) <= 1e-9):
        return
    d, t = min_separation(tA, PA, tB, PB)
    end = min(tA[-1], tB[-1])
    T = np.linspace(0, end, 4001)
    A = np.stack([np.interp(T, tA, PA[:, c]) for c in range(3)], axis=1)
    B = np.stack([np.interp(T, tB, PB[:, c]) for c in range(3)], axis=1)
    dense = np.linalg.norm(A - B, axis=1).min()
    assert d <= dense + 1e-9                                # never above any sampled distance
    assert d >= dense - 20 * (va + vb) * end / 4000          # and close to the dense minimum
    at = np.array([np.interp(t, tA, PA[:, c]) - np.interp(t, tB, PB[:, c]) for c in range(3)])
    assert np.linalg.norm(at) == pytest.approx(d, abs=1e-9)  # attained at the reported time


def test_the_planners_separation_check_sees_a_head_on_route():
    other = (np.array([0.0, 20.0]), np.array([[20.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))   # flies −x at speed 1
    check = SeparationCheck([other], separation=2.0, speed=1.0, start_time=0.0, step=0.5)
    head_on = np.array([[[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [20.0, 0.0, 0.0]]])
    aside = head_on + [0.0, 5.0, 0.0]
    assert check.shortfall(head_on)[0] > 0
    assert check.shortfall(aside)[0] == 0


@pytest.fixture(scope="module")
def team():
    return fly_team(bundled_scenario("case1"), bundled_truth("case1-turn-popup"), ALG,
                    FlightParams(**SMALL, uavs=3, separation=2.0, team_spacing=6.0), seed=1)


def test_a_team_of_three_keeps_the_separation(team):
    m = team_metrics(team)
    assert len(m["uavs"]) == 3 and len(m["pairs"]) == 3
    assert m["separation_kept"] and m["min_separation"] >= 2.0
    for pair in m["pairs"]:                                  # the exact check, again by dense sampling
        i, j = (k - 1 for k in pair["uavs"])
        fa, fb = team.flights[i], team.flights[j]
        end = min(fa.duration, fb.duration)
        T = np.linspace(0, end, 20001)
        A = np.stack([np.interp(T, fa.times, fa.points[:, c]) for c in range(3)], axis=1)
        B = np.stack([np.interp(T, fb.times, fb.points[:, c]) for c in range(3)], axis=1)
        assert np.linalg.norm(A - B, axis=1).min() >= pair["min_separation"] - 0.05
    assert all(f.world is team.flights[0].world for f in team.flights)   # one world


def test_fly_uavs_writes_every_ucav(tmp_path, capsys):
    out = tmp_path / "team"
    argv = ["fly", "--problem", "ucav-case1", "--algorithm", "de", "--set", "population_size=10", "--uavs", "2",
            "--budget", "150", "--replan-every", "20", "--truth", "case1-turn-popup", "--out", str(out),
            "--flight-set", "initial_budget=300", "--flight-set", "check_every=4", "--flight-set", "sample_step=1",
            "--frames", "3", "--no-video"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "(drawn)" in text and "UCAV 2:" in text and "min_separation" in text
    record = json.loads((out / "flight.json").read_text())
    assert len(record["uavs"]) == 2 and record["pairs"][0]["uavs"] == [1, 2]
    assert math.isfinite(record["metrics"]["min_separation"])
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert rows[0] == "uav,t,x,y,z,plan" and {r.split(",")[0] for r in rows[1:]} == {"1", "2"}
    assert (out / "flight.gif").stat().st_size > 0 and (out / "plan-history-uav2.png").exists()
    assert main(argv) == 2                                   # refuses to overwrite
    assert "--overwrite" in capsys.readouterr().err


TEAM_SPEC = """
title = "team"
seed = 3
runs = 1
[run]
kind = "flight"
budget = 150
initial_budget = 300
check_every = 4.0
measure_step = 0.5
sample_step = 1.0
replan_every = 30.0
uavs = 2
[reports]
measure = "time_inside"
convergence = false
solutions = false
[[problems]]
name = "ucav-case1"
run = { truth = "case1-turn-popup" }
[[algorithms]]
name = "de"
population_size = 10
"""


def test_a_flight_experiment_flies_a_team(tmp_path):
    from metaswarm.experiments import load_experiment, read_record, run_experiment

    spec = tmp_path / "team.toml"
    spec.write_text(TEAM_SPEC)
    run_experiment(load_experiment(spec), tmp_path / "out", workers=1, progress=False)
    (record,) = [read_record(f) for f in (tmp_path / "out" / "records").rglob("run-*.json")]
    m = record["metrics"]
    assert len(m["uavs"]) == 2 and m["separation_kept"] == (m["min_separation"] >= 2.0)
    assert m["time_inside"] == pytest.approx(sum(u["time_inside"] for u in m["uavs"]))
    assert m["evaluations"] == record["result"]["evaluations"] == sum(u["evaluations"] for u in m["uavs"])
