"""The UCAV problems: registry entries, the decision vector of Eq. (15), conformance."""

import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.base.errors import ConfigError
from metaswarm.core.problem import Problem
from metaswarm.registry import get_registry
from metaswarm.testing import check_problem
from metaswarm_ucav import UcavProblem, bundled_scenario, evaluate_polylines
from metaswarm_ucav.scenario import BUNDLED

REGISTRY = get_registry()


def test_registered_problems():
    for case in BUNDLED:
        p = REGISTRY.make_problem(f"ucav-{case}")
        assert isinstance(p, UcavProblem) and p.name == f"ucav-{case}" and p.scenario.name == case
        assert p.dimension == 20 and p.sample_step == 0.5
    p = REGISTRY.make_problem("ucav-case1", waypoints=6, sample_step=0.25)
    assert p.dimension == 12 and p.sample_step == 0.25 and p.params == {"sample_step": 0.25, "waypoints": 6}


def test_the_scenario_file_problem(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('name = "mine"\nwaypoints = 4\n[[zones]]\ncenter = [40, 60]\nradius = 5\n')
    p = REGISTRY.make_problem("ucav", scenario=str(f))
    assert p.name == "ucav" and p.scenario.name == "mine" and p.dimension == 8
    with pytest.raises(ConfigError, match="missing required field 'scenario'"):
        REGISTRY.make_problem("ucav")
    with pytest.raises(ConfigError, match="no such file"):
        REGISTRY.make_problem("ucav", scenario=str(tmp_path / "none.toml"))


@pytest.mark.parametrize("params, message", [
    ({"sample_step": 0}, "sample_step = 0 is invalid"),
    ({"sample_step": float("nan")}, "sample_step"),
    ({"waypoints": 0}, "waypoints = 0 is invalid"),
    ({"dim": 3}, "unknown field 'dim'"),
])
def test_bad_problem_parameters(params, message):
    with pytest.raises(ConfigError, match=message):
        REGISTRY.make_problem("ucav-case1", **params)


def test_bounds_U7_U9():
    p = REGISTRY.make_problem("ucav-case3")
    z_min, z_max = p.scenario.z_limits
    assert p.lower.tolist() == [-30] * 10 + [z_min] * 10
    assert p.upper.tolist() == [30] * 10 + [z_max] * 10


def forward_eq15(scenario, W):
    """Eq. (15) as printed: rotate (x − x_S, y − y_S) by −θ; z unchanged."""
    theta = math.atan2(scenario.target[1] - scenario.start[1], scenario.target[0] - scenario.start[0])
    M = np.array([[math.cos(theta), math.sin(theta), 0], [-math.sin(theta), math.cos(theta), 0], [0, 0, 1]])
    rel = W - np.array([scenario.start[0], scenario.start[1], 0.0])
    return rel @ M.T


@settings(max_examples=50)
@given(case=st.sampled_from(BUNDLED), D=st.integers(1, 15), seed=st.integers(0, 2**32 - 1))
def test_decode_is_the_inverse_of_eq15(case, D, seed):
    p = REGISTRY.make_problem(f"ucav-{case}", waypoints=D)
    rng = np.random.default_rng(seed)
    x = p.lower + rng.random(p.dimension) * (p.upper - p.lower)
    W = p.decode(x).waypoints
    assert W.shape == (D + 2, 3)
    assert W[0].tolist() == p.scenario.start_point.tolist() and W[-1].tolist() == p.scenario.target_point.tolist()
    local = forward_eq15(p.scenario, W[1:-1])
    L = math.hypot(p.scenario.target[0] - p.scenario.start[0], p.scenario.target[1] - p.scenario.start[1])
    assert local[:, 0] == pytest.approx(np.arange(1, D + 1) * L / (D + 1), abs=1e-9)   # x'_k = k·L'/(D+1)
    assert local[:, 1] == pytest.approx(x[:D], abs=1e-9)                               # y'_k
    assert local[:, 2].tolist() == x[D:].tolist()                                      # z_k
    assert p.encode(W) == pytest.approx(x, abs=1e-9)


def test_encode_rejects_points_off_the_planes():
    p = REGISTRY.make_problem("ucav-case1")
    W = p.decode(np.zeros(20)).waypoints
    W[3, 0] += 1.0
    with pytest.raises(ValueError, match="planes"):
        p.encode(W)


def test_evaluate_equals_the_polyline_api_and_terms():
    p = REGISTRY.make_problem("ucav-case2")
    rng = np.random.default_rng(4)
    X = p.lower + rng.random((7, 20)) * (p.upper - p.lower)
    f = p.penalised_cost(p.evaluate(X))
    W = np.stack([p.decode(x).waypoints for x in X])
    assert np.array_equal(f, evaluate_polylines(p.scenario, W).total)
    assert np.array_equal(f, p.terms(X).total)
    assert p.terms(X[0]).total[0] == f[0]


@pytest.mark.parametrize("name", [f"ucav-{c}" for c in BUNDLED])
def test_conformance(name):
    """The conformance suite takes unconstrained problems: it checks the penalised cost ``F`` every
    default run ranks by; the constraint values get the same batch checks below."""
    check_problem(PenalisedCost(REGISTRY.make_problem(name)), n=24)
    check_problem(PenalisedCost(REGISTRY.make_problem(name, waypoints=2, sample_step=2.0)), n=8)


class PenalisedCost(Problem):
    """``F`` of Eq. (2) of a UCAV problem as an unconstrained problem."""

    def __init__(self, ucav):
        super().__init__(ucav.lower, ucav.upper, name=ucav.name)
        self.ucav = ucav

    def evaluate(self, X):
        return self.ucav.penalised_cost(self.ucav.evaluate(X))


@pytest.mark.parametrize("name", [f"ucav-{c}" for c in BUNDLED])
def test_constraint_values_do_not_depend_on_the_batch(name):
    p = REGISTRY.make_problem(name)
    X = np.random.default_rng(3).uniform(p.lower, p.upper, (41, p.dimension))
    whole = p.evaluate(X)
    perm = np.random.default_rng(4).permutation(41)
    shuffled = p.evaluate(X[perm])
    assert np.array_equal(shuffled.costs, whole.costs[perm]) and np.array_equal(shuffled.ineq, whole.ineq[perm])
    for i in (0, 17, 40):
        one = p.evaluate(X[i:i + 1])
        assert one.costs[0] == whole.costs[i] and np.array_equal(one.ineq[0], whole.ineq[i])


def test_pickles():
    p = REGISTRY.make_problem("ucav-case1")
    X = np.random.default_rng(0).uniform(p.lower, p.upper, (5, 20))
    clone = pickle.loads(pickle.dumps(p))
    a, b = clone.evaluate(X), p.evaluate(X)
    assert np.array_equal(a.costs, b.costs) and np.array_equal(a.ineq, b.ineq)
    assert clone.constraint_handling == p.constraint_handling and clone.penalty_factor == 5.0


def test_a_smooth_path_just_below_z_max_is_feasible():
    """Z_max is the grid maximum plus the margin (U7), so a gentle path at Z_max − 0.1 clears the
    terrain everywhere, even at the re-check step; its altitude term is then close to 1."""
    p = REGISTRY.make_problem("ucav-case3")
    s = p.scenario
    lateral = np.array([4, 8, 12, 15, 17, 17, 15, 12, 8, 4.0])
    W = p.decode(np.concatenate([lateral, np.full(10, s.z_limits[1] - 0.1)])).waypoints
    t = evaluate_polylines(s, W, 0.01).row()
    assert t["feasible"] and t["L_under"] == 0 and t["N_impossible"] == 0 and t["total"] <= 3
    assert 0.9 < t["altitude"] < 1
