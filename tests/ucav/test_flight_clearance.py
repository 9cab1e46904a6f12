"""The certified clearance of what the UCAV flies (flight/clearance.py): fillet chords, their
sagittas, the slope bound and the envelope check; the flight's terrain measurements."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from metaswarm import ConfigError
from metaswarm_ucav import bundled_scenario
from metaswarm_ucav.flight import FlightParams, flight_metrics
from metaswarm_ucav.flight.clearance import arc_chord_mask, certified_under, fillet_chords, slope_bound
from metaswarm_ucav.flight.simulate import Flight, Plan
from metaswarm_ucav.smoothing import smooth_path
from metaswarm_ucav.terrain import ElevationGrid, GridTerrain, SineTerrain
from metaswarm_ucav.truth import Truth, World

coord = st.floats(-20, 20, allow_nan=False)
polyline = st.lists(st.tuples(coord, coord, st.floats(-3, 6)), min_size=3, max_size=6).map(np.array)


def _dense_arcs(W, spacing=0.01):
    """Points of the smoothed path's arcs (between each fillet's entry and exit), densely."""
    sm = smooth_path(W, spacing=spacing)
    return sm.points[np.concatenate([[False], sm.sagitta > 0])]


@settings(max_examples=60, deadline=None)
@given(polyline)
@example(np.array([(0.0, 0.0, 0.0), (0.0, 0.0, 1.975267379678768e-162), (0.0, 0.0, 1.0)]))   # a tiny first segment
def test_fillet_chords_lie_on_the_smoothed_path_and_the_sagitta_bounds_the_arc(W):
    P, sag = fillet_chords(W[None], chords=6)
    sm = smooth_path(W, spacing=0.002)
    dist = np.min(np.linalg.norm(P[0][:, None] - sm.points[None], axis=2), axis=1)
    assert dist.max() <= 0.002          # every chord end is on the arc (within the sampling)
    # every dense point of the smoothed path lies within its chord's sagitta of some chord
    A, B = P[0, :-1], P[0, 1:]
    d = B - A
    L2 = np.maximum(np.einsum("kc,kc->k", d, d), 1e-300)
    q = sm.points[:, None, :] - A[None]
    u = np.clip(np.einsum("nkc,kc->nk", q, d) / L2, 0, 1)
    gap = np.linalg.norm(q - u[..., None] * d[None], axis=2) - sag[0][None]
    assert gap.min(axis=1).max() <= 0.002


def test_slope_bound_holds_and_nearest_grids_are_refused():
    t = SineTerrain(0.2, 0.1)
    G = slope_bound(t)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-100, 100, (2, 20000))
    e = 1e-6
    gx = (t.height(x + e, y) - t.height(x - e, y)) / (2 * e)
    gy = (t.height(x, y + e) - t.height(x, y - e)) / (2 * e)
    assert np.hypot(gx, gy).max() <= G
    H = rng.uniform(0, 5, (6, 7))
    grid = GridTerrain(ElevationGrid(H, cell_size=(2.0, 0.5)))
    xs, ys = rng.uniform(0.1, 11.9, 5000), rng.uniform(0.1, 2.4, 5000)
    ggx = (grid.height(xs + e, ys) - grid.height(xs - e, ys)) / (2 * e)
    ggy = (grid.height(xs, ys + e) - grid.height(xs, ys - e)) / (2 * e)
    assert np.hypot(ggx, ggy).max() <= slope_bound(grid) + 1e-6
    with pytest.raises(ConfigError, match="nearest"):
        slope_bound(GridTerrain(ElevationGrid(H, interpolation="nearest")))


def test_an_arc_through_a_ridge_is_found_although_the_polyline_is_clear():
    # a ridge z = 4 − |x − 10| (bilinear grid, kinks on the nodes); the polyline climbs to the
    # crest at x = 10 and descends: the polyline is clear, its fillet at the crest cuts the ridge
    xs = np.arange(0, 21)
    H = np.tile(4.0 - np.abs(xs - 10.0), (5, 1))
    grid = GridTerrain(ElevationGrid(H, origin=(0.0, -2.0)))
    W = np.array([[2.0, 0.0, 0.5], [10.0, 0.0, 4.3], [18.0, 0.0, 0.5]])
    polyline_under, _ = grid.under_length(W[:-1], W[1:], 0.5)
    assert polyline_under.sum() == 0
    assert (grid.clearance(_dense_arcs(W)) < 0).any()
    P, sag = fillet_chords(W[None])
    assert certified_under(grid, P, sag, 0.5, 1e-9)[0] > 0
    assert certified_under(grid, P, sag, 0.5, 1e-9, only=arc_chord_mask(3))[0] > 0


@settings(max_examples=60, deadline=None)
@given(polyline, st.floats(0.0, 3.0))
def test_a_certified_envelope_has_no_arc_point_below_the_terrain(W, lift):
    t = SineTerrain()
    if np.linalg.norm(np.diff(W, axis=0), axis=1).min() < 0.1:
        return   # (a point has no length below the terrain: U12 measures length)
    W = W.copy()
    W[:, 2] += lift
    P, sag = fillet_chords(W[None])
    if certified_under(t, P, sag, 0.5, 1e-9, exclude_start=False, exclude_end=False)[0] == 0:
        dense = smooth_path(W, spacing=0.01).points
        assert t.clearance(dense).min() >= -1e-9


def test_flight_measures_the_clearance_on_the_scenarios_own_terrain():
    sc = bundled_scenario("spso-terrain")
    terrain = sc.terrain_model
    S, T = sc.start_point, sc.target_point
    times = np.linspace(0.0, 1.0, 201)
    # a straight track 1 unit below the ground in the middle: the grid's heights, not Eq. (1)
    mid = 0.5 * (S + T)
    ground = float(terrain.height(mid[0], mid[1]))
    pts = np.array([S, [mid[0], mid[1], ground - 1.0], T])
    sm = smooth_path(pts, speed=1.0, spacing=0.25)
    points = np.stack([np.interp(times * sm.length, sm.distance, sm.points[:, c]) for c in range(3)], axis=1)
    plan = Plan(0, 0.0, "take-off", S, pts, np.zeros(2), 0.0, 0.0, 10, 1.0, [], sm)
    truth = Truth()
    f = Flight(sc, truth, World(sc, truth), FlightParams(replan_every=None), "x", 0, [plan],
               times * sm.length, points, np.zeros(times.size, dtype=int), (0, 0))
    m = flight_metrics(f)
    expected = min(terrain.clearance(points).min(), terrain.clearance(f.route).min())
    assert m["min_clearance"] == pytest.approx(expected)
    assert m["min_clearance"] <= -0.5
    assert m["under_length"] > 0 and not m["feasible"]
    assert math.isfinite(m["true_cost"]) and m["true_cost"] > sc.penalty
