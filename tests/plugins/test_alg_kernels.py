"""Kernels of PIO, PPPIO, PSO and DE against values worked out by hand from the equations.

Random draws are fixed by hand; the operator tests check that each operator draws them from
``ctx.rng`` in the documented shape (A3: ``rand`` per component by default, per pigeon as an
option; A15: per component).
"""

import itertools
import math

import numpy as np
import pytest

from metaswarm import RunContext, SwarmState
from metaswarm_de import DeSelection, DeTrial
from metaswarm_de.kernels import de_trial, donor_indices, donor_scales
from metaswarm_pio import LandmarkHalving, MapCompass, ParallelLandmark
from metaswarm_predator_prey import PredatorPrey, PreySelection, predator_prey
from metaswarm_pio.kernels import (
    EPS, fitness, halved, landmark_count, landmark_move, landmark_weight, map_compass,
    printed_landmark_weight, velocity_decay, weighted_center,
)
from metaswarm_pso import PersonalBest, PsoUpdate
from metaswarm_pso.kernels import improved_bests, pso_velocity

approx = pytest.approx


def close(actual, expected):
    np.testing.assert_allclose(actual, np.asarray(expected, dtype=float), rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------------------------ map and compass
def test_map_compass_eqs_16_17():
    X = np.array([[1.0, 2.0], [3.0, 4.0]])
    V = np.array([[0.5, -0.5], [0.0, 1.0]])
    x_g = np.array([2.0, 2.0])
    r = np.array([[0.5], [0.25]])
    X_new, V_new = map_compass(X, V, x_g, decay=velocity_decay(math.log(2.0), 1, 0.1, "iteration"), r=r)  # 1/2
    # V = V/2 + r (X_g - X)
    close(V_new, [[0.25 + 0.5, -0.25 + 0.0], [0.0 - 0.25, 0.5 - 0.5]])
    close(X_new, [[1.75, 1.75], [2.75, 4.0]])


def test_map_compass_velocity_memory_decays_with_t():
    X, V, g, r = np.zeros((1, 1)), np.ones((1, 1)), np.zeros(1), np.zeros((1, 1))
    assert map_compass(X, V, g, velocity_decay(0.2, 3, 0.3, "iteration"), r)[1][0, 0] == approx(math.exp(-0.6))


def test_velocity_decay_readings_a19():
    assert velocity_decay(0.2, 3, 0.015, "iteration") == approx(math.exp(-0.6))   # as printed, e^(-R t)
    assert velocity_decay(0.2, 3, 0.015, "step") == approx(math.exp(-0.2))        # e^(-R) at every step
    assert velocity_decay(0.2, 3, 0.015, "progress") == approx(math.exp(-0.003))  # e^(-R t/Nc)


def test_map_compass_per_component_rand_moves_each_component_by_its_own_draw():
    X, V, g = np.zeros((1, 2)), np.zeros((1, 2)), np.array([1.0, 1.0])
    X_new, _ = map_compass(X, V, g, 1.0, np.array([[0.25, 0.75]]))
    close(X_new, [[0.25, 0.75]])  # off the line towards X_g, which one rand per pigeon cannot leave


# ------------------------------------------------------------------------------ fitness, centre
def test_fitness_is_inverse_cost():
    assert fitness(np.array([1.0, 3.0])).tolist() == approx([1 / (1 + EPS), 1 / (3 + EPS)])


def test_fitness_shifts_negative_costs_first():
    # A4: f - min(f) + eps
    w = fitness(np.array([-1.0, 1.0, 3.0]))
    assert w.tolist() == approx([1 / EPS, 1 / (2 + EPS), 1 / (4 + EPS)])


def test_fitness_of_inf_costs():
    assert fitness(np.array([2.0, np.inf])).tolist() == [1 / (2 + EPS), 0.0]
    assert fitness(np.array([np.inf, np.inf])).tolist() == [1.0, 1.0]


def test_weighted_center_eq_19_without_np_factor():
    X = np.array([[0.0, 0.0], [4.0, 8.0]])
    # weights 1 and 1/3: X_c = (1/3)(4, 8) / (4/3) = (1, 2)   (A6: no N_p in the denominator)
    assert weighted_center(X, np.array([1.0, 3.0])).tolist() == approx([1.0, 2.0])
    assert weighted_center(X, np.array([5.0, np.inf])).tolist() == [0.0, 0.0]
    assert weighted_center(X, np.array([np.inf, np.inf])).tolist() == [2.0, 4.0]


# ------------------------------------------------------------------------------ landmark
def test_landmark_move_eqs_20_and_26():
    X = np.array([[0.0, 0.0], [2.0, -2.0]])
    x_c = np.array([1.0, 1.0])
    r = np.array([[0.5], [1.0]])
    close(landmark_move(X, x_c, r), [[0.5, 0.5], [1.0, 1.0]])
    close(landmark_move(X, x_c, r, omega=0.5), [[0.25, 0.25], [1.5, -0.5]])


def test_halving_and_landmark_count():
    sizes = [150]
    while sizes[-1] > 1:
        sizes.append(halved(sizes[-1]))
    assert sizes == [150, 75, 38, 19, 10, 5, 3, 2, 1]
    assert halved(1) == 1
    assert landmark_count(0.5, 150) == 75
    assert landmark_count(0.5, 5) == 3  # c*Np rounded up
    assert landmark_count(0.3, 10) == 3  # not 4 through 0.3*10 = 3.0000000000000004
    assert landmark_count(0.01, 10) == 1


def test_landmark_weight_eq_25_as_read_in_a9():
    assert landmark_weight(0.2, 0.0) == approx(0.2)
    assert landmark_weight(0.2, 0.5) == approx(0.6)
    assert landmark_weight(0.2, 1.0) == approx(1.0)


def test_landmark_weight_eq_25_as_printed():
    assert printed_landmark_weight(0.2, 1, 200) == approx(1.0 / 200)  # (0.2 + 0.8)/200: near 0 at the start
    assert printed_landmark_weight(0.2, 200, 200) == approx((0.2 + 160.0) / 200)


# ------------------------------------------------------------------------------ predator-prey
def test_predator_prey_eqs_21_22_normalised():
    X = np.array([[1.0, 9.0], [5.0, 5.0], [8.0, 2.0]])
    costs = np.array([1.0, 3.0, 2.0])  # the worst is row 1
    span = np.array([10.0, 10.0])
    u = np.array([1.0, -0.5])
    out = predator_prey(X, costs, span, u, rho=0.1, rho_push=0.1, offset_decay=0.5)
    # z = x/10; p = (0.5, 0.5) + 0.1 * (1 - 0.5) * (1, -0.5) = (0.55, 0.475)
    # row 0: delta = (-0.45, 0.425) -> z += (-0.1 e^-0.45, +0.1 e^-0.425)
    # row 2: delta = (0.25, -0.275) -> z += (+0.1 e^-0.25, -0.1 e^-0.275)
    expected = 10 * np.array([
        [0.1 - 0.1 * math.exp(-0.45), 0.9 + 0.1 * math.exp(-0.425)],
        [0.55, 0.475],  # the worst pigeon takes the predator's position
        [0.8 + 0.1 * math.exp(-0.25), 0.2 - 0.1 * math.exp(-0.275)],
    ])
    close(out, expected)
    kept = predator_prey(X, costs, span, u, rho=0.1, rho_push=0.1, offset_decay=0.5, worst_becomes_predator=False)
    assert kept[1].tolist() == [5.0, 5.0]
    close(kept[[0, 2]], expected[[0, 2]])
    # a push rho of its own, decaying: rho' = 0.5 * 0.2 = 0.1 -> the same moves with rho = 0.1 for the predator
    apart = predator_prey(X, costs, span, u, rho=0.1, rho_push=0.2, offset_decay=0.5, push_decay=0.5)
    close(apart, expected)


def test_predator_prey_raw_coordinates():
    X = np.array([[0.0], [1.0]])
    out = predator_prey(X, np.array([0.0, 1.0]), np.ones(1), np.array([0.3]), rho=0.5, rho_push=0.5, offset_decay=0.0)
    # p = x_worst = 1 (no offset at t = Nc); prey at 0: delta = -1 -> x = -0.5 e^-1
    close(out, [[-0.5 * math.exp(-1.0)], [1.0]])


def test_predator_prey_euclidean_pushes_along_the_unit_direction():
    X = np.array([[3.0, 4.0], [0.0, 0.0], [0.0, 0.0]])
    costs = np.array([0.0, 2.0, 1.0])  # the worst (row 1) is the predator, at the origin (offset 0)
    out = predator_prey(X, costs, np.ones(2), np.zeros(2), rho=0.1, rho_push=0.5, euclidean=True)
    # row 0: distance 5, direction (0.6, 0.8): moves 0.5 e^-5 along it; row 2 sits on the predator and stays
    close(out, [[3.0 + 0.6 * 0.5 * math.exp(-5.0), 4.0 + 0.8 * 0.5 * math.exp(-5.0)], [0.0, 0.0], [0.0, 0.0]])


# ------------------------------------------------------------------------------ PSO
def test_pso_velocity_a15():
    X, V, P = np.array([[0.0, 0.0]]), np.array([[1.0, -1.0]]), np.array([[1.0, 1.0]])
    g = np.array([2.0, -2.0])
    r1, r2 = np.array([[0.5, 0.25]]), np.array([[0.1, 0.2]])
    V_new = pso_velocity(X, V, P, g, 0.5, 1.0, 2.0, r1, r2, vmax=np.array([10.0, 10.0]))
    # 0.5 (1, -1) + 1 (0.5, 0.25)(1, 1) + 2 (0.1, 0.2)(2, -2)
    close(V_new, [[0.5 + 0.5 + 0.4, -0.5 + 0.25 - 0.8]])
    clamped = pso_velocity(X, V, P, g, 0.5, 1.0, 2.0, r1, r2, vmax=np.array([1.0, 0.5]))
    assert clamped.tolist() == [[1.0, -0.5]]


def test_personal_best_update():
    P, P_cost = improved_bests(np.array([[1.0], [2.0]]), np.array([1.0, 5.0]), np.array([[0.0], [0.0]]), np.array([2.0, 3.0]))
    assert P.tolist() == [[1.0], [0.0]] and P_cost.tolist() == [1.0, 3.0]
    P, P_cost = improved_bests(np.array([[1.0], [2.0]]), np.array([np.inf, 1.0]), np.array([[0.0], [0.0]]), np.array([np.inf, 2.0]))
    assert P.tolist() == [[0.0], [2.0]] and P_cost.tolist() == [np.inf, 1.0]


# ------------------------------------------------------------------------------ DE
def test_donor_indices_by_hand():
    k = np.array([[0, 0, 0, 0, 3], [0, 0, 0, 0, 2], [0, 0, 0, 0, 1]])
    r1, r2, r3 = donor_indices(k)
    # i = 0: r1 = 1 (skip 0); r2 = 2 (skip 0, 1); r3 = 3 (skip 0, 1, 2)
    assert (r1[0], r2[0], r3[0]) == (1, 2, 3)
    # i = 4: r1 = 3; r2 = 2 (below 3 and 4); r3 = 1 (below 2, 3, 4)
    assert (r1[4], r2[4], r3[4]) == (3, 2, 1)
    # i = 2: r1 = 0; r2 = 1 (skip 0); r3 = 3 (skip 0, 1, 2)
    assert (r1[2], r2[2], r3[2]) == (0, 1, 3)


@pytest.mark.parametrize("n", [4, 5, 7])
def test_donor_indices_cover_every_triple_exactly_once(n):
    """Over all draws, each i gets every ordered triple of distinct others exactly once: uniform."""
    scales = donor_scales(n)
    assert scales == (n - 1, n - 2, n - 3)
    for i in range(n):
        triples = set()
        for draw in itertools.product(*(range(m) for m in scales)):
            k = np.zeros((3, n), dtype=np.intp)
            k[:, i] = draw
            triples.add(tuple(int(r[i]) for r in donor_indices(k)))
        assert len(triples) == (n - 1) * (n - 2) * (n - 3)
        assert all(len({i, *t}) == 4 for t in triples)


def test_donor_indices_below_four_draw_with_repetition():
    assert donor_scales(3) == (3, 3, 3)
    k = np.array([[0, 0, 2], [1, 1, 1], [2, 0, 0]])
    assert [r.tolist() for r in donor_indices(k)] == k.tolist()


def test_de_trial_rand_1_bin():
    X = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 4.0, 6.0], [3.0, 3.0, 3.0]])
    r1, r2, r3 = np.array([1, 0, 0, 0]), np.array([2, 2, 1, 1]), np.array([3, 3, 3, 2])
    u = np.array([[0.95, 0.1, 0.95], [0.1, 0.1, 0.1], [0.95, 0.95, 0.95], [0.95, 0.95, 0.95]])
    trial = de_trial(X, r1, r2, r3, F=0.5, CR=0.9, u=u, j_rand=np.array([0, 2, 1, 2]))
    # i = 0: v = x1 + 0.5 (x2 - x3) = (0.5, 1.5, 2.5); crossover takes j = 1 (u < CR) and j_rand = 0
    assert trial[0].tolist() == [0.5, 1.5, 0.0]
    # i = 1: every u < CR: the whole donor x0 + 0.5 (x2 - x3) = (-0.5, 0.5, 1.5)
    assert trial[1].tolist() == [-0.5, 0.5, 1.5]
    # i = 2: only the forced component j = 1 of x0 + 0.5 (x1 - x3) = (-1, -1, -1)
    assert trial[2].tolist() == [2.0, -1.0, 6.0]
    # i = 3: only j = 2 of x0 + 0.5 (x1 - x2) = (-0.5, -1.5, -2.5)
    assert trial[3].tolist() == [3.0, 3.0, -2.5]


# ------------------------------------------------------------------------------ operators draw as documented
def _state(n=4, d=3, seed=0, **extra):
    rng = np.random.default_rng(seed)
    X = rng.random((n, d)) * 10 - 5
    costs = np.einsum("ij,ij->i", X, X)
    i = int(costs.argmin())
    fields = dict(X=X, V=rng.random((n, d)) - 0.5, costs=costs, best_x=X[i].copy(), best_cost=float(costs[i]),
                  iteration=4, evaluations=40)
    fields.update(extra)
    return SwarmState(**fields)


def _ctx(d=3, seed=5, planned=10):
    return RunContext(np.full(d, -5.0), np.full(d, 5.0), np.random.default_rng(seed), planned)


@pytest.mark.parametrize("rand, shape", [("per_component", (4, 3)), ("per_individual", (4, 1))])
@pytest.mark.parametrize("decay", ["iteration", "step", "progress"])
def test_map_compass_operator_draws_rand_in_the_chosen_shape(rand, shape, decay):
    st = _state()
    out = MapCompass(R=0.3, rand=rand, decay=decay).step(st, _ctx(planned=10))
    r = np.random.default_rng(5).random(shape)
    X_new, V_new = map_compass(st.X, st.V, st.best_x, velocity_decay(0.3, 4, 0.4, decay), r)
    assert np.array_equal(out["X"], X_new) and np.array_equal(out["V"], V_new)


def test_landmark_halving_operator_keeps_best_half_with_their_fields():
    st = _state(n=5, costs=np.array([5.0, 1.0, 4.0, 2.0, 3.0]), pbest_cost=np.arange(5.0))
    ctx = _ctx()
    ctx.per_individual = frozenset({"X", "costs", "V", "pbest_cost"})  # as the engine derives it from the run's operators
    out = LandmarkHalving(rand="per_individual").step(st, ctx)
    keep = [1, 3, 4]
    assert out["costs"].tolist() == [1.0, 2.0, 3.0]
    assert np.array_equal(out["V"], st.V[keep]) and out["pbest_cost"].tolist() == [1.0, 3.0, 4.0]
    # X_c weights 1, 1/2, 1/3 -> (6 x1 + 3 x3 + 2 x4) / 11
    x_c = (6 * st.X[1] + 3 * st.X[3] + 2 * st.X[4]) / 11
    r = np.random.default_rng(5).random((3, 1))
    assert np.allclose(out["X"], st.X[keep] + r * (x_c - st.X[keep]), rtol=1e-10)


@pytest.mark.parametrize("omega_reading, omega", [("from_s", 0.2 + 0.8 * 5 / 10), ("printed", (0.2 + 0.8 * 5) / 10)])
def test_parallel_landmark_operator(omega_reading, omega):
    st = _state(n=4, costs=np.array([4.0, 1.0, 3.0, 2.0]), iteration=5)
    out = ParallelLandmark(c=0.5, s=0.2, omega=omega_reading).step(st, _ctx(planned=10))
    x_c = (2 * st.X[1] + st.X[3]) / 3  # the best two, weights 1 and 1/2
    r = np.random.default_rng(5).random((4, 3))  # per component (A3)
    assert np.allclose(out["X"], st.X + r * omega * (x_c - st.X), rtol=1e-10)
    assert set(out) == {"X"}


def test_predator_prey_operator_draws_u_in_minus_one_one():
    st = _state(iteration=2)
    ctx = _ctx(planned=8)
    out = PredatorPrey(rho=0.05).step(st, ctx)
    u = 2 * np.random.default_rng(5).random(3) - 1
    assert np.array_equal(out["X"], predator_prey(st.X, st.costs, ctx.span, u, 0.05, 0.05, offset_decay=1 - 2 / 8))
    assert set(out) == {"X"}


def test_predator_prey_operator_readings_and_greedy_selection():
    st = _state(iteration=2)
    ctx = _ctx(planned=8)
    out = PredatorPrey(rho=0.05, rho_push=0.1, push_decay=True, distance="euclidean", acceptance="greedy").step(st, ctx)
    u = 2 * np.random.default_rng(5).random(3) - 1
    expected = predator_prey(st.X, st.costs, ctx.span, u, 0.05, 0.1, 0.75, 0.75, euclidean=True)
    assert np.array_equal(out["X"], expected)
    assert out["parent_X"] is st.X and out["parent_cost"] is st.costs
    moved = np.einsum("ij,ij->i", out["X"], out["X"])
    sel = PreySelection().step(SwarmState(**{**st.fields(), **out, "costs": moved}), ctx)
    assert np.array_equal(sel["costs"], np.where(moved < st.costs, moved, st.costs))


def test_pso_operators_draw_per_component():
    st = _state(pbest_X=_state(seed=9).X)
    ctx = _ctx()
    out = PsoUpdate().step(st, ctx)
    rng = np.random.default_rng(5)
    r1, r2 = rng.random((4, 3)), rng.random((4, 3))
    V = pso_velocity(st.X, st.V, st.pbest_X, st.best_x, 0.7298, 1.49618, 1.49618, r1, r2, 0.2 * ctx.span)
    assert np.array_equal(out["V"], V) and np.array_equal(out["X"], st.X + V)
    assert PersonalBest().setup(st, ctx)["pbest_cost"].tolist() == st.costs.tolist()


def test_pso_inertia_schedule_a17():
    st = _state(pbest_X=_state(seed=9).X, iteration=5)
    a = PsoUpdate(w=0.9, w_end=0.4).step(st, _ctx(planned=10))
    b = PsoUpdate(w=0.65).step(st, _ctx(planned=10))  # 0.9 + (0.4 - 0.9) * 5/10
    assert np.allclose(a["V"], b["V"], rtol=1e-12)


def test_de_operators_keep_parents_and_select():
    st = _state(n=6)
    out = DeTrial().step(st, _ctx())
    assert out["parent_X"] is st.X and out["parent_cost"] is st.costs
    trial_costs = np.einsum("ij,ij->i", out["X"], out["X"])
    sel = DeSelection().step(SwarmState(**{**st.fields(), **out, "costs": trial_costs}), _ctx())
    assert np.all(sel["costs"] == np.minimum(trial_costs, st.costs))


@pytest.mark.parametrize("t, expected", [(0, 0.9), (2, 0.8), (8, 0.5), (10, 0.4), (15, 0.4)])
def test_pso_inertia_falls_from_w_to_w_end(t, expected):
    """A17: ``w(t) = w + (w_end − w)·t/Nc``, from ``w`` at t = 0 to ``w_end`` at t = Nc (and no
    further past the plan). With c1 = c2 = 0 the velocity is the inertia term alone."""
    st = _state(pbest_X=_state(seed=9).X, iteration=t)
    out = PsoUpdate(w=0.9, w_end=0.4, c1=0.0, c2=0.0, vmax=10.0).step(st, _ctx(planned=10))
    np.testing.assert_allclose(out["V"], expected * st.V, rtol=1e-12)


def test_pso_inertia_can_rise_too():
    st = _state(pbest_X=_state(seed=9).X, iteration=3)
    out = PsoUpdate(w=0.2, w_end=0.6, c1=0.0, c2=0.0, vmax=10.0).step(st, _ctx(planned=4))
    np.testing.assert_allclose(out["V"], 0.5 * st.V, rtol=1e-12)
