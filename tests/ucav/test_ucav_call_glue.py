"""The shortcuts of one cost call change no bit: the segment vectors the cost model hands the
terrain, the chunking settled from a bound of the samples, the penalties added only for violated
columns, and a terrain subclass's own sampling still used by the totals-only path."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm_ucav.cost import MAX_SAMPLES_PER_PATH, CostModel, takes_vectors
from metaswarm_ucav.scenario import bundled_scenario
from metaswarm_ucav.terrain import SineTerrain

from test_ucav_sample_blocks import random_paths

CASE1 = bundled_scenario("case1")


def segments(W):
    n, p, _ = W.shape
    start = np.zeros((n, p - 1), dtype=bool)
    start[:, 0] = True
    end = np.zeros_like(start)
    end[:, -1] = True
    return W[:, :-1].reshape(-1, 3), W[:, 1:].reshape(-1, 3), start.ravel(), end.ravel()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40), waypoints=st.integers(0, 12),
       step=st.sampled_from([0.5, 0.1, 0.03]))
def test_the_terrain_given_the_segment_vectors_gives_the_lengths_it_computes_itself(seed, n, waypoints, step):
    W = random_paths(seed, n, waypoints)
    A, B, start, end = segments(W)
    D = W[:, 1:] - W[:, :-1]
    L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
    terrain = CASE1.terrain_model
    own, _ = terrain.under_length(A, B, step, exclude_start=start, exclude_end=end, with_error=False)
    given_, _ = terrain.under_length(A, B, step, exclude_start=start, exclude_end=end, with_error=False,
                                     vectors=(D.reshape(-1, 3), L.reshape(-1)))
    assert np.array_equal(own, given_)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 60), waypoints=st.integers(0, 12),
       chunk_points=st.sampled_from([64, 1_000, 5_000, 1 << 18]), chunk_paths=st.sampled_from([1, 3, 4096]))
def test_a_batch_the_bound_calls_one_chunk_is_one_chunk_when_counted(seed, n, waypoints, chunk_points, chunk_paths):
    model = CostModel(CASE1)
    model.chunk_points, model.chunk_paths = chunk_points, chunk_paths
    W = random_paths(seed, n, waypoints)
    D = W[:, 1:] - W[:, :-1]
    L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
    for step in (0.5, 0.05):
        if model._one_chunk(L.sum(axis=1), L.shape[1], step):
            assert list(model._chunks(L, step)) == [(0, n)]


def test_the_bound_counts_no_sample_too_few():
    model = CostModel(CASE1)
    W = random_paths(3, 200, 8)
    D = W[:, 1:] - W[:, :-1]
    L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
    step = 0.5
    exact = np.maximum(1.0, np.ceil(L / step)).sum(axis=1) + 1
    bound = L.sum(axis=1) / step * (1 + 1e-9) + (L.shape[1] + 2)
    assert np.all(bound >= exact)
    assert np.all(bound <= exact + L.shape[1] + 2)
    model.chunk_points = int(exact.sum())          # the counted samples fit; the bound's margin does not
    assert not model._one_chunk(L.sum(axis=1), L.shape[1], step)
    assert list(model._chunks(L, step)) == [(0, 200)]


def test_a_path_over_the_sample_limit_is_still_refused():
    model = CostModel(CASE1)
    W = random_paths(1, 2, 3)
    step = float(np.linalg.norm(W[0, 1] - W[0, 0])) / (2 * MAX_SAMPLES_PER_PATH)
    D = W[:, 1:] - W[:, :-1]
    L = np.sqrt(np.einsum("nmc,nmc->nm", D, D))
    assert not model._one_chunk(L.sum(axis=1), L.shape[1], step)


@settings(max_examples=40, deadline=None)
@given(G=st.lists(st.tuples(*[st.sampled_from([0.0, 0.0, 0.25, 3.0, 1e-300])] * 3), min_size=1, max_size=20),
       seed=st.integers(0, 2**32 - 1))
def test_penalties_are_added_column_after_column_as_before(G, seed):
    model = CostModel(CASE1)
    G = np.array(G)
    objective = np.random.default_rng(seed).random(G.shape[0]) * 3
    F = objective.copy()
    for j in range(3):                                          # the order of terms(): power, collision, smoothing
        F += np.where(G[:, j] > 0, model.penalty + G[:, j], 0.0)
    got = model.penalised(objective, G)
    assert np.array_equal(got, F)
    assert got is not objective


class _CountingSineTerrain(SineTerrain):
    """Eq. (1) whose sampling counts its calls (a subclass's own ``sample_clearance``)."""

    calls = 0

    def sample_clearance(self, starts, steps, counts):
        type(self).calls += 1
        return super().sample_clearance(starts, steps, counts)


def test_the_totals_only_path_uses_a_subclass_own_sampling():
    W = random_paths(5, 10, 6)
    A, B, start, end = segments(W)
    plain = SineTerrain(CASE1.terrain.a, CASE1.terrain.b)
    counting = _CountingSineTerrain(CASE1.terrain.a, CASE1.terrain.b)
    want, _ = plain.under_length(A, B, 0.5, exclude_start=start, exclude_end=end, with_error=False)
    got, _ = counting.under_length(A, B, 0.5, exclude_start=start, exclude_end=end, with_error=False)
    assert _CountingSineTerrain.calls == 1
    assert np.array_equal(got, want)


def numpy_objective_and_constraints(model, L_traj, A_traj, L_inside, L_under, n_impossible, n_total):
    """The numpy form of the last stage of :meth:`CostModel.constrained` and :meth:`CostModel.penalised`."""
    objective = np.maximum(0.0, 1.0 - model.L_ST / L_traj)
    objective += (A_traj - model.z_min) / (model.z_max - model.z_min)
    if model.diameter_sum > 0:
        objective += np.minimum(1.0, L_inside / model.diameter_sum)
    G = np.empty((L_traj.shape[0], 3))
    G[:, 0] = np.maximum(0.0, L_traj - model.max_length) / L_traj
    G[:, 1] = L_under / L_traj
    G[:, 2] = n_impossible / n_total
    F = objective.copy()
    for j in range(3):
        violated = G[:, j] > 0
        if violated.any():
            F += np.where(violated, model.penalty + G[:, j], 0.0)
    return objective, G, F


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 50), n_total=st.integers(1, 80),
       case=st.sampled_from(["case1", "case2", "case3"]), over=st.booleans())
def test_the_compiled_last_stage_gives_numpy_s_values_bit_for_bit(seed, n, n_total, case, over):
    from metaswarm_ucav.cost_kernel import objective_and_constraints

    model = CostModel(bundled_scenario(case))
    rng = np.random.default_rng(seed)
    L_traj = model.L_ST * (1 + rng.random(n) * (3.0 if over else 0.2))   # some beyond the power limit
    L_traj[rng.random(n) < 0.2] = model.L_ST                             # 1 − L_ST/L_traj = +0
    A_traj = model.z_min + rng.random(n) * (model.z_max - model.z_min)
    L_inside = rng.random(n) * 2 * model.diameter_sum * (rng.random(n) < 0.6)
    L_under = rng.random(n) * (rng.random(n) < 0.3)
    n_impossible = rng.integers(0, n_total + 1, n) * (rng.random(n) < 0.3)
    want = numpy_objective_and_constraints(model, L_traj, A_traj, L_inside, L_under, n_impossible, n_total)
    got = objective_and_constraints(L_traj, A_traj, L_inside, L_under, n_impossible, float(model.L_ST),
                                    float(model.z_min), float(model.z_max - model.z_min), model.diameter_sum,
                                    float(model.max_length), n_total, float(model.penalty), True)
    for a, b in zip(got, want):
        assert a.shape == b.shape and np.array_equal(a, b)
        assert np.array_equal(np.signbit(a), np.signbit(b))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40), waypoints=st.integers(0, 12))
def test_total_is_the_penalised_constrained_form(seed, n, waypoints):
    model = CostModel(CASE1)
    W = random_paths(seed, n, waypoints)
    objective, G = model.constrained(W)
    assert np.array_equal(model.total(W), model.penalised(objective, G))
    assert np.array_equal(model.total(W), model.terms(W).total)


class _OlderSineTerrain(SineTerrain):
    """A terrain whose ``under_length`` predates ``vectors=`` (a third party's override)."""

    def under_length(self, starts, ends, step, *, exclude_start=None, exclude_end=None, tolerance=1e-9,
                     with_error=True):
        return super().under_length(starts, ends, step, exclude_start=exclude_start, exclude_end=exclude_end,
                                    tolerance=tolerance, with_error=with_error)


def test_a_terrain_without_the_vectors_keyword_still_serves_the_cost_model():
    W = random_paths(11, 20, 6)
    model = CostModel(CASE1)
    older = CostModel(CASE1)
    older.terrain = _OlderSineTerrain(CASE1.terrain.a, CASE1.terrain.b)
    assert not takes_vectors(older.terrain) and takes_vectors(model.terrain)
    older._terrain_takes_vectors = takes_vectors(older.terrain)  # what __init__ sets for the scenario's terrain
    assert np.array_equal(older.total(W), model.total(W))
    assert np.array_equal(older.terms(W).L_under, model.terms(W).L_under)
